# Imports a BVH file in headless Blender and writes every bone head's world
# position in every frame as CSV: "frame,bone,x,y,z" (Blender frame numbers
# from 1, metres in Blender's Z-up world).
#
#   blender -b --factory-startup --python-exit-code 3 \
#       --python blender_bvh_positions.py -- IN.bvh OUT.csv GLOBAL_SCALE [...]
#
# Any number of IN OUT SCALE triples, imported one after the other into an
# emptied scene (one Blender start for all). GLOBAL_SCALE is metres per BVH
# unit (0.01 for centimetres). The importer is
# run with its defaults for the axes (BVH -Z forward, Y up), which turns the
# Y-up BVH world into Blender's Z-up one by Rx(+90 deg).
#
# Debian's Blender 3.4 importer opens files with mode 'rU', which Python 3.11
# rejects; builtins.open is wrapped to drop the 'U' (DESIGN.md section 7).

import builtins
import sys

import bpy

_open = builtins.open


def _open_without_u(file, mode="r", *args, **kwargs):
    if isinstance(mode, str) and "U" in mode:
        mode = mode.replace("U", "") or "r"
    return _open(file, mode, *args, **kwargs)


builtins.open = _open_without_u


def export_positions(bvh_path, csv_path, global_scale):
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj, do_unlink=True)
    bpy.ops.import_anim.bvh(filepath=bvh_path, global_scale=global_scale, axis_forward="-Z",
                            axis_up="Y", rotate_mode="NATIVE", frame_start=1,
                            use_fps_scale=False, update_scene_fps=False,
                            update_scene_duration=True)
    armatures = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
    if len(armatures) != 1:
        raise RuntimeError("%s: %d armatures after the import" % (bvh_path, len(armatures)))
    armature = armatures[0]
    with _open(bvh_path) as f:
        frames = next(int(line.split()[1]) for line in f if line.startswith("Frames:"))
    scene = bpy.context.scene
    with _open(csv_path, "w") as out:
        out.write("frame,bone,x,y,z\n")
        for frame in range(1, frames + 1):
            scene.frame_set(frame)
            world = armature.matrix_world
            for bone in armature.pose.bones:
                p = world @ bone.head
                out.write("%d,%s,%.9f,%.9f,%.9f\n" % (frame, bone.name, p.x, p.y, p.z))


def main():
    argv = sys.argv[sys.argv.index("--") + 1:]
    if len(argv) == 0 or len(argv) % 3 != 0:
        raise SystemExit("give IN.bvh OUT.csv GLOBAL_SCALE triples after --")
    for i in range(0, len(argv), 3):
        export_positions(argv[i], argv[i + 1], float(argv[i + 2]))


main()
