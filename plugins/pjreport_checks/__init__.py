"""Built-in design checks of pjreport. Each module is one plugin."""
