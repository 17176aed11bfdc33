"""missionseq.ephem"""
