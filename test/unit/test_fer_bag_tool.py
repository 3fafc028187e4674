"""tools/make_fer_bag.py's command line: bad options are one argparse line, not a traceback."""
import importlib.util
import os

import pytest

TOP = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..'))


def _tool():
    spec = importlib.util.spec_from_file_location(
        'make_fer_bag', os.path.join(TOP, 'tools', 'make_fer_bag.py'))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize('seed, match', [('-1', 'must be 0 or more'), ('x', 'not an integer')])
def test_bad_seed_is_refused_before_any_work(tmp_path, capsys, seed, match):
    out = tmp_path / 'fer.bag'
    with pytest.raises(SystemExit) as exit_info:
        _tool().main(['--seed', seed, '--output', str(out)])
    assert exit_info.value.code == 2
    error = capsys.readouterr().err
    assert match in error and 'Traceback' not in error
    assert not out.exists()
