"""Builds the Model Exchange test FMUs of cosim/tests/fmus/ (C models with
known solutions, see me_models.c) the way cosim/tests/support/me_fmus.rs
does: one `cc -shared` per model, zipped with its description.

    python tests/python/me_fmus.py OUTDIR     # writes OUTDIR/<Model>.fmu
"""

import os
import subprocess
import sys
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCES = os.path.join(HERE, "..", "..", "cosim", "tests", "fmus")
MODELS = ["MeDecay", "MeOscillator", "MeBall", "MeCounter", "MeStiff"]


def compile_fmu(name, out_dir, source, flag, xml, binary):
    """OUT_DIR/<name>.fmu: SOURCE compiled with -D<FLAG> as the entry BINARY,
    zipped with XML as modelDescription.xml."""
    os.makedirs(out_dir, exist_ok=True)
    so = os.path.join(out_dir, name + ".so")
    cc = os.environ.get("CC", "cc")
    subprocess.run([cc, "-shared", "-fPIC", "-O2", "-o", so, "-D" + flag, source, "-lm"], check=True)
    path = os.path.join(out_dir, name + ".fmu")
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(xml, "modelDescription.xml")
        z.write(so, binary)
    return path


def build(name, out_dir):
    """OUT_DIR/<name>.fmu (binaries/linux64/<name>.so + modelDescription.xml)."""
    return compile_fmu(name, out_dir, os.path.join(SOURCES, "me_models.c"), "MODEL_" + name[len("Me"):].upper(),
                       os.path.join(SOURCES, name + ".xml"), f"binaries/linux64/{name}.so")


if __name__ == "__main__":
    for model in MODELS:
        print(build(model, sys.argv[1]))
