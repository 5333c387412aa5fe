"""Where batches run: worker processes on this machine (:mod:`.local`) or a Ray cluster
(:mod:`.ray`). Nothing here knows what it runs: physics hands a pool its worker's
initializer and the function to call, and puts the results back in order, so the
executor changes no result."""

from evohum.parallel.errors import (
           EXECUTORS,
           ClusterError,
           ExecutorUnavailable,
           WorkerError,
           check_executor,
)
from evohum.parallel.local import (
           WorkerPool,
           chunk_bounds,
           limit_blas_threads,
           map_chunks,
           start_method,
           worker_setup,
)

__all__ = ["EXECUTORS", "ClusterError", "ExecutorUnavailable", "WorkerError", "check_executor", "WorkerPool",
           "chunk_bounds", "limit_blas_threads", "map_chunks", "start_method", "worker_setup"]
