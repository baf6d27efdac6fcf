"""Post-processing: reads what the writers wrote (fields.h5, summary.json), never the solver's state, so
a report can be rebuilt from a finished run directory."""
