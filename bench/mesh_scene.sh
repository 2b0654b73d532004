# Sourced by the mesh benchmarks: mesh_scene MESH prints a scene with the mesh file MESH
# (centimetres) as a Lambert 0.6 object, centre 4 cm above mouse4's four sensors.
mesh_scene() {
  cat <<TOML
units = "cm"
[emitter]
intensity = 1.0
exponent = 1.0
[receiver]
area = 0.01
exponent = 1.0
[[sensors]]
name = "F1"
position = [3.0, 2.0, 0.0]
[[sensors]]
name = "F2"
position = [9.0, 5.0, 0.0]
[[sensors]]
name = "F3"
position = [6.0, 10.0, 0.0]
[[sensors]]
name = "F4"
position = [2.0, 9.0, 0.0]
[object]
shape = "mesh"
mesh = "$1"
mesh_units = "cm"
position = [5.0, 6.0, 4.0]
[material]
model = "lambert"
reflectance = 0.6
[simulation]
model = "raytrace"
samples = 2000
TOML
}
