"""Built-in alignment-deviation models of pjreport. Each module is one plugin."""
