"""missionseq.lang"""
