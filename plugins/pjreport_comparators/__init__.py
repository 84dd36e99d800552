"""Built-in empirical comparators of pjreport (envelopes labelled "comparison"). Each module is one plugin."""
