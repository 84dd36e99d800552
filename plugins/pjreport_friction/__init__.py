"""Built-in interface-friction tables of pjreport. Each module is one plugin."""
