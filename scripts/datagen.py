"""Helpers shared by the set-up scripts that derive test data: the output
folder, a package tarball from the npm registry (cached under CACHE/deb),
and rotations."""
import os
import sys
import tarfile
import urllib.request

import numpy as np


def output_dir(cache, name):
    """CACHE/name, created; exits the script when its `done` marker is there
    (the data were derived already). Returns path(n) -> CACHE/name/n."""
    out = os.path.join(cache, name)
    if os.path.exists(os.path.join(out, "done")):
        sys.exit(0)
    os.makedirs(out, exist_ok=True)
    return lambda n: os.path.join(out, n)


def rotation(axis, degrees):
    """The 3x3 rotation about x (0), y (1) or z (2) by `degrees`."""
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    R = np.eye(3)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def npm_tarball(cache, package, version):
    """Path of PACKAGE@VERSION's tarball, downloaded once (atomically)."""
    base = package.split("/")[-1]
    path = os.path.join(cache, "deb", f"{package.strip('@').replace('/', '-')}-{version}.tgz")
    if not os.path.exists(path):
        os.makedirs(os.path.dirname(path), exist_ok=True)
        url = f"https://registry.npmjs.org/{package}/-/{base}-{version}.tgz"
        data = urllib.request.urlopen(url, timeout=120).read()
        with open(path + ".part", "wb") as f:
            f.write(data)
        os.replace(path + ".part", path)
    return path


def npm_member(cache, package, version, member):
    """The text of file `member` (a path inside the tarball, "package/...")
    of PACKAGE@VERSION."""
    with tarfile.open(npm_tarball(cache, package, version)) as t:
        return t.extractfile(member).read().decode()
