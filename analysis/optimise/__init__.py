"""The objective and its optimisation on the model: SLSQP starts and the trust region."""
