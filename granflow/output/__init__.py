"""Writers: fields (XDMF), checkpoints, summary, progress. They receive Functions and numbers, never UFL
forms; post-processing reads what they wrote."""
