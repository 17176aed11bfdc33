"""missionseq.dynamics"""
