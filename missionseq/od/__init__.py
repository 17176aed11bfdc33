"""missionseq.od: orbit determination from ground tracking (covariance analysis and batch least
squares).

- :mod:`~missionseq.od.stations`: ground stations (geodetic/geocentric/Cartesian location,
  horizon axes, inertial state at an epoch);
- :mod:`~missionseq.od.measurements`: range, range-rate, azimuth, elevation and their partials;
- :mod:`~missionseq.od.batch`: tracking schedules, information matrix, formal covariance, mapping,
  simulated measurements, an iterated batch least-squares estimator;
- :mod:`~missionseq.od.trajectory`: states and STMs at the tracking epochs from the propagator.

See docs/estimation.md.
"""
from missionseq.od.batch import (EstimateResult, Observations, Strand, TrackingGeometry, apriori_information,
                                 batch_least_squares, design, formal_covariance, information_matrix,
                                 map_covariance, sample_times, schedule, simulate)
from missionseq.od.errors import ODError
from missionseq.od.measurements import MEASUREMENT_TYPES, UNITS, elevation_deg, measure
from missionseq.od.stations import (GroundStation, geocentric_to_body_fixed, geodetic_to_body_fixed,
                                    station_from_location)
from missionseq.od.trajectory import stm_trajectory

__all__ = ["EstimateResult", "Observations", "Strand", "TrackingGeometry", "apriori_information",
           "batch_least_squares", "design", "formal_covariance", "information_matrix", "map_covariance",
           "sample_times", "schedule", "simulate", "ODError", "MEASUREMENT_TYPES", "UNITS", "elevation_deg",
           "measure", "GroundStation", "geocentric_to_body_fixed", "geodetic_to_body_fixed",
           "station_from_location", "stm_trajectory"]
