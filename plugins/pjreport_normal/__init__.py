"""Built-in normal-force backends of pjreport (analytical). Each module is one plugin."""
