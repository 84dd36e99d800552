"""Built-in face-pressure models of pjreport. Each module is one plugin."""
