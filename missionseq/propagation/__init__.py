"""missionseq.propagation"""
