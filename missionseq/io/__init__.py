"""missionseq.io"""
