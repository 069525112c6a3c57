# The default seabed: 256 m x 256 m terrain at 2 m resolution, 15-30 m deep, sloping down to the east,
# with a ridge west of the centre, scattered rocks and a pipeline lying on the bottom.
name: seabed
description: Heightfield terrain 15-30 m deep with a ridge, rocks and a pipeline.
seabed:
  type: heightmap
  heightmap: seabed_heightmap.png   # 16-bit grey, brighter = shallower
  resolution: 2.0                   # m per pixel (129 x 129 pixels)
  depth_range: [15.0, 30.0]
  center_ne: [0.0, 0.0]
rocks:
  count: 60
  seed: 7
  radius: [0.3, 1.2]
  area_ne: [[-110, -110], [110, 110]]
pipelines:
  - name: pipeline
    points_ne: [[-120, -30], [-40, -8], [30, 5], [120, 40]]
    diameter: 0.6
    color: [0.70, 0.40, 0.15]
