"""tools/make_fer_bag.py's command line: bad options are one argparse line, not a traceback."""
import pytest

# tools/ is on the path (conftest.py): these tests drive the tool's main.
import make_fer_bag


@pytest.mark.parametrize('seed, match', [('-1', 'must be 0 or more'), ('x', 'not a whole number')])
def test_bad_seed_is_refused_before_any_work(tmp_path, capsys, seed, match):
    out = tmp_path / 'fer.bag'
    with pytest.raises(SystemExit) as exit_info:
        make_fer_bag.main(['--seed', seed, '--output', str(out)])
    assert exit_info.value.code == 2
    error = capsys.readouterr().err
    assert match in error and 'Traceback' not in error
    assert not out.exists()
