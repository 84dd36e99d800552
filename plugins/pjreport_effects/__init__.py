"""Built-in candidate effects of the measured-data loop (``pjreport diagnose``), one per module."""
