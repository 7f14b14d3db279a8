"""Commander: arming, modes, failsafes and mission execution (pure core)."""
