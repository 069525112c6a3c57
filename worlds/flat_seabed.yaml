# A flat sandy bottom at 20 m depth (1 km x 1 km).
name: flat_seabed
description: Flat bottom at 20 m depth.
seabed: {type: flat, depth: 20.0, extent: 1000.0}
