"""make install's Python part: the package installed under a prefix imports and renders from
there alone (no build tree on the path), and so does the installed rsv tool."""
import os
import subprocess
import sys

import pytest

BUILD = os.environ.get("RSV_BUILD_DIR")


@pytest.mark.skipif(not BUILD, reason="RSV_BUILD_DIR (the CMake build tree) is not given")
def test_installed_package(tmp_path):
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", BUILD, "--prefix", str(prefix)], check=True,
                   capture_output=True)
    site = prefix / "lib" / f"python{sys.version_info[0]}.{sys.version_info[1]}" / "dist-packages"
    assert (site / "rsv" / "__init__.py").exists()
    code = ("import rsv, numpy as np\n"
            "q = np.random.default_rng(0).uniform(-1, 1, (3, 500))\n"
            "img = rsv.render(rsv.Samples(*q, 1 + 100 * np.exp(-(q ** 2).sum(0) / 0.1)), "
            "size=(32, 32), radius=0.3)\n"
            "print(rsv.__file__, np.asarray(img).shape)\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(site)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                       cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith(str(site)) and "(32, 32, 4)" in p.stdout
    tool = subprocess.run([str(prefix / "bin" / "rsv"), "--version"], capture_output=True,
                          text=True, env={**env, "LD_LIBRARY_PATH": str(prefix / "lib")})
    assert tool.returncode == 0 and "0." in tool.stdout + tool.stderr
