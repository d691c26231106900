# algorithms: SAC, TD3, CAE, intrinsic-reward models, OAC and the training loop (issue 4 onwards).
# Nothing is built here yet; the module's target appears with its first algorithm.
