"""The chained data-driven model: local models in phase windows, chained prediction, metrics, IO."""
