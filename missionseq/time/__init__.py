"""missionseq.time"""
