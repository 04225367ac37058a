"""Build ``sample_blends/office.blend`` from ``scripts/office_spec.json``.

    python scripts/build_sample_office.py [--spec scripts/office_spec.json] [--out sample_blends/office.blend] [--overwrite]
    blender -b -P scripts/build_sample_office.py -- [--out ...] [--overwrite]

The file is written atomically (a temporary file beside it, then renamed), never over an existing
file unless ``--overwrite`` is given, and without a ``.blend1`` backup.

The room (``skylight_addon.core.office_model``): thick walls with the window's reveal, Lambertian
grey materials with the measured diffuse reflectances (the ``Radiance plastic`` node group with
no specular part), the glazing as a thin non-refracting neutral filter (the ``Radiance trans``
node group of colour 0.73, transmissivity 1, all of it specular: camera, diffuse and shadow rays
all pass straight through with 73 % of their value and nothing is reflected, so direct sun and
sky reach the room as shadow rays rather than as caustics), the 64-point workplane sensor grid,
the vertical sensor and the camera at the eye point, the calibrated Luminance / Illuminance
passes (``blender/passes.py``), and the site on ``Scene.skylight_site``.

The committed file is built by ``make sample-blends``, under bpy 4.2 (the oldest Blender the
extension supports), because Blender 4.2 cannot read files saved by 5.0 while 5.0 reads 4.2's.
"""

import argparse
import math
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import bpy  # noqa: E402
from mathutils import Vector  # noqa: E402

from skylight_addon.core.atomic import atomic_path, check_writable  # noqa: E402
from skylight_addon.core.errors import SkylightError  # noqa: E402
from skylight_addon.core.office_model import load_spec, office_polygons, workplane_points  # noqa: E402
from skylight_addon.core.radiance import MaterialSpec  # noqa: E402

#: The glazing's visible transmittance comes from the spec; everything else is Lambertian.
GLAZING = "glazing"


def _material(name, spec):
    """The spec's material as its Radiance equivalent (``blender.materials``): the glazing as
    ``trans`` of colour tau, transmissivity 1 and transmitted specularity 1 (a neutral filter,
    straight through, nothing reflected), everything else as ``plastic`` of the measured
    diffuse reflectance and no specular part (Lambertian): the materials
    ``scripts/validate_office.py`` gives rtrace."""
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender.materials import radiance_material

    if name == GLAZING:
        tau = float(spec["window"]["glazing"]["visible_transmittance"])
        material = radiance_material(MaterialSpec("trans", name, (tau,) * 3, transmissivity=1.0,
                                                  transmitted_specular=1.0))
        material.diffuse_color = (0.6, 0.8, 0.9, 0.3)
        material["skylight_visible_transmittance"] = tau
    else:
        rho = float(spec["materials"][name]["diffuse"])
        material = radiance_material(MaterialSpec("plastic", name, (rho,) * 3))
        material["skylight_diffuse_reflectance"] = rho
    return material


def _mesh_object(scene, name, polygons, material):
    verts, faces = [], []
    for poly in polygons:
        start = len(verts)
        verts.extend(tuple(v) for v in poly.vertices)
        faces.append(tuple(range(start, start + len(poly.vertices))))
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(verts, [], faces)
    mesh.validate()
    mesh.materials.append(material)
    obj = bpy.data.objects.new(name, mesh)
    scene.collection.objects.link(obj)
    return obj


def _set_site(scene, spec):
    """The spec's site on ``Scene.skylight_site``; returns the modules registered for it (to
    unregister once the file is saved: the bpy module crashes at exit on classes with Python
    callbacks left registered)."""
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender import register_modules, site_props

    site = spec["site"]
    registered = [] if hasattr(bpy.types.Scene, "skylight_site") else [site_props]
    register_modules(registered)
    if hasattr(scene, "skylight_site"):
        props = scene.skylight_site
        props.latitude = math.radians(site["latitude"])
        props.longitude = math.radians(site["longitude"])
        props.time_zone_mode = "OFFSET"
        props.utc_offset_hours = site["utc_offset_hours"]
        props.north_offset = math.radians(site["north_offset_deg"])
        # Marks the settings as this layout (radians), or opening the file would migrate them
        # as skylight 0.1's degrees.
        props.version = site_props.SETTINGS_VERSION
    scene["skylight_site_name"] = site["name"]
    scene["skylight_site_latlon"] = (site["latitude"], site["longitude"])
    return registered


def build(spec_path, out_path, overwrite=False):
    """Build the office into a fresh file and save it to ``out_path`` (atomically; an existing
    file only with ``overwrite``)."""
    # needs bpy: only what runs in Blender imports it
    from skylight_addon.blender import passes, render_setup, sensor_grids, unregister_modules

    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    check_writable(out_path, overwrite)  # before the build: fail fast
    spec = load_spec(spec_path)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.name = "office"
    polygons = office_polygons(spec)
    materials = {}
    for poly in polygons:
        if poly.material not in materials:
            materials[poly.material] = _material(poly.material, spec)
    groups = {}
    for poly in polygons:
        groups.setdefault(poly.group, []).append(poly)
    for group, polys in groups.items():
        _mesh_object(scene, group, polys, materials[polys[0].material])

    points, normals = workplane_points(spec)
    step = abs(spec["sensors"]["workplane"]["x"][1] - spec["sensors"]["workplane"]["x"][0])
    sensor_grids.create_sensor_grid(scene, "workplane", points, normals, cell_size_m=0.9 * step)
    vertical = spec["sensors"]["vertical_at_camera"]
    sensor_grids.create_sensor_grid(scene, "vertical sensor", [vertical["point"]], [vertical["normal"]],
                               cell_size_m=0.1)

    cam_spec = spec["camera"]
    data = bpy.data.cameras.new("eye")
    data.sensor_fit = "HORIZONTAL"
    data.angle = math.radians(cam_spec["horizontal_fov_deg"])
    data.clip_start = 0.05
    camera = bpy.data.objects.new("eye", data)
    camera.location = cam_spec["location"]
    look = Vector(cam_spec["look_at"]) - Vector(cam_spec["location"])
    camera.rotation_euler = look.to_track_quat("-Z", "Y").to_euler()
    scene.collection.objects.link(camera)
    scene.camera = camera
    scene.render.resolution_x, scene.render.resolution_y = cam_spec["resolution"]
    render_setup.configure_measurement_render(scene, samples=256, seed=0)
    passes.setup_calibrated_passes(scene)  # Luminance and Illuminance passes on UI renders
    registered = _set_site(scene, spec)
    scene["skylight_office_spec"] = Path(spec_path).name
    try:
        with atomic_path(out_path, overwrite) as tmp:
            Path(tmp).unlink()  # saving over an existing file would make Blender keep a .blend1
            bpy.ops.wm.save_as_mainfile(filepath=str(Path(tmp).resolve()), compress=True,
                                        copy=True)
    finally:
        unregister_modules(registered)
    return out_path


def main(argv=None):
    if argv is None:
        argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", default=str(ROOT / "scripts" / "office_spec.json"))
    parser.add_argument("--out", default=str(ROOT / "sample_blends" / "office.blend"))
    parser.add_argument("--overwrite", action="store_true",
                        help="replace an existing --out file (make sample-blends passes it)")
    args = parser.parse_args(argv)

    try:
        if Path(args.out).exists() and not args.overwrite:
            raise SkylightError(f"{args.out} already exists; add --overwrite to replace it")
        print(f"wrote {build(args.spec, args.out, overwrite=args.overwrite)}")
    except SkylightError as err:
        print(f"build_sample_office: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    status = main()
    if bpy.app.version < (5, 0, 0) and not bpy.app.binary_path:
        # The bpy 4.2 module crashes while Python shuts down once a property with a Python
        # update callback was registered; the file is saved by now, so leave without shutdown.
        sys.stdout.flush()
        os._exit(status)
    sys.exit(status)
