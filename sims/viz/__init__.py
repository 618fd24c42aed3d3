"""Pictures: the offscreen renderer, the video writer and the plots (run, rig, sweep)."""
