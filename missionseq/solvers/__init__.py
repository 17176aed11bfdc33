"""missionseq.solvers"""
