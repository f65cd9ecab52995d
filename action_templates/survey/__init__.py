"""The seismic self-survey: shots, synthetic seismograms, picks and the refraction inversion
(:mod:`.refraction`, :mod:`.waveforms`, :mod:`.sensor`, :mod:`.run`)."""
