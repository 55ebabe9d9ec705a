"""The inference engine: match a condition, resolve ties right to left by occupancy, explain."""
