"""missionseq.interp"""
