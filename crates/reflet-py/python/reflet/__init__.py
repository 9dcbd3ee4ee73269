"""reflet: a physically based renderer and BRDF laboratory, from Python.

    import reflet
    scene = reflet.load("scenes/cornell.toml")
    image = scene.render(spp=64)                 # float32 (H, W, 3), linear
    reflet.write_image("box.png", image)

    params = scene.parameters()                  # keys name the file's fields
    params["materials.gold.roughness"] = 0.1
    params.update()                              # rebuilds what changed

    m = reflet.Material(type="cook-torrance", roughness=0.3, metalness=1)
    f = m.eval(wo, wi)                           # (N, 3) directions in, (N, 3) values out

See docs/python.md for every function and the conventions.
"""

from ._errors import RenderInterrupted, SceneError
from ._material import Material
from ._reflet import __version__
from ._scene import Parameters, Scene, load, load_dict, loads, write_image

__all__ = [
    "Material",
    "Parameters",
    "RenderInterrupted",
    "Scene",
    "SceneError",
    "__version__",
    "load",
    "load_dict",
    "loads",
    "write_image",
]
