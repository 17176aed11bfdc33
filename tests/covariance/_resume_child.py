"""Child process for the resume test: a Monte Carlo run committing to a results store."""
import sys

import numpy as np

from missionseq.covariance import Execution, ResultsStore, monte_carlo
from missionseq.covariance.toys import BusyPlanner

MEAN = np.array([1.0, -2.0, 0.5, 1e-3, 2e-3, -1e-3])
COV = np.diag([0.4, 0.2, 20.0, 6e-10, 2e-10, 2e-9])
PLANNER = BusyPlanner(iterations=700, fail_above=1.9)


def run(store_path, samples, resume, executor="serial", workers=1, progress=None):
    store = ResultsStore(store_path) if store_path else None
    ex = Execution(executor=executor, workers=workers, store=store, resume=resume, progress=progress)
    return monte_carlo(PLANNER, MEAN, COV, samples=samples, seed=2024, execution=ex)


if __name__ == "__main__":
    run(sys.argv[1], int(sys.argv[2]), resume=True, executor=sys.argv[3], workers=int(sys.argv[4]))
