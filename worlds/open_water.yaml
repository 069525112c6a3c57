# Open water: no seabed, no obstacles.
name: open_water
description: Unbounded open water, no seabed or obstacles.
