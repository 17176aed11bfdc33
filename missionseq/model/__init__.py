"""missionseq.model"""
