"""The mesh benchmarks' scene: scenes/mouse4-lambert.toml (mouse4's four sensors) with its
object replaced by a mesh file in centimetres, Lambert 0.6, its centre 4 cm above the board."""


def mesh_scene_args(root, mesh):
    """The scene argument and overrides of a glint command for the mesh file `mesh`."""
    return [f"{root}/scenes/mouse4-lambert.toml", "--set", 'object.shape="mesh"', "--set", f'object.mesh="{mesh}"', "--set", 'object.mesh_units="cm"',
            "--set", "object.position=[5.0, 6.0, 4.0]", "--set", "material.reflectance=0.6"]
