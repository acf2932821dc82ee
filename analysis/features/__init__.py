"""Features of a simulation record: smoothing, phase, Fourier series and the extracted features."""
