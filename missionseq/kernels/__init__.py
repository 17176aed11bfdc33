"""missionseq.kernels"""
