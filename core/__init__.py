"""ThrottleLab core: pure math. No I/O, no threads, no clocks, no settings."""
