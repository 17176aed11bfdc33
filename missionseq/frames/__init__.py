"""missionseq.frames"""
