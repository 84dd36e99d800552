"""Report sections of the measured-data loop: the diagnosis and the published friction band."""
