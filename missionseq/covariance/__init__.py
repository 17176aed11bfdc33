"""missionseq.covariance"""
