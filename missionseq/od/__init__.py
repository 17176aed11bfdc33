"""missionseq.od"""
