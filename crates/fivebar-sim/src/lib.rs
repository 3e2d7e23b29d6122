//! Closed-loop simulation of the 5-bar on a rapier2d plant, with MCAP logs.
