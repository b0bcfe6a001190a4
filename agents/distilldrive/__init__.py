"""DistillDrive at small scale: a privileged teacher on structured states and its training."""
