"""Builds the FMI 3.0 test FMUs of cosim/tests/fmus/ (C models with known
answers, see fmi3_models.c; descriptions in fmus/fmi3/) the way
cosim/tests/support/fmi3_fmus.rs does: one `cc -shared` per model, zipped
with its description, the binary under FMI 3.0's platform folder.

    python tests/python/fmi3_fmus.py OUTDIR     # writes OUTDIR/<Model>.fmu
"""

import os
import platform
import subprocess
import sys
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCES = os.path.join(HERE, "..", "..", "cosim", "tests", "fmus")
MODELS = ["Fmi3Decay", "Fmi3Oscillator", "Fmi3Ball", "Fmi3Stair", "Fmi3Arrays", "Fmi3Types"]


def build(name, out_dir):
    """OUT_DIR/<name>.fmu (binaries/x86_64-linux/<name>.so + modelDescription.xml)."""
    os.makedirs(out_dir, exist_ok=True)
    so = os.path.join(out_dir, name + ".so")
    flag = "-DMODEL_" + name[len("Fmi3"):].upper()
    cc = os.environ.get("CC", "cc")
    subprocess.run([cc, "-shared", "-fPIC", "-O2", "-o", so, flag, os.path.join(SOURCES, "fmi3_models.c"), "-lm"],
                   check=True)
    path = os.path.join(out_dir, name + ".fmu")
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(os.path.join(SOURCES, "fmi3", name + ".xml"), "modelDescription.xml")
        z.write(so, f"binaries/{platform.machine()}-linux/{name}.so")
    return path


if __name__ == "__main__":
    for model in MODELS:
        print(build(model, sys.argv[1]))
