"""The command line lists its subcommands and reports the version from package.xml."""
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _run(*args):
    return subprocess.run([sys.executable, '-m', 'seat_twin.cli.main', *args],
                          capture_output=True, text=True, timeout=120)


def test_version_comes_from_package_xml():
    want = re.search(r'<version>([^<]+)</version>', (ROOT / 'package.xml').read_text()).group(1)
    out = _run('--version')
    assert out.returncode == 0
    assert out.stdout.strip() == f'seat-twin {want}'


def test_help_lists_subcommands():
    out = _run('--help')
    assert out.returncode == 0, out.stderr
    from seat_twin.cli.main import SUBCOMMAND_MODULES
    import importlib.util
    present = [m for m in SUBCOMMAND_MODULES
               if importlib.util.find_spec(f'seat_twin.cli.{m}') is not None]
    assert present, 'no subcommand modules present'
    for mod in present:
        assert mod.replace('_', '-') in out.stdout, f'{mod} missing from --help'
