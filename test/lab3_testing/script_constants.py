"""Read constants of the package's scripts without importing them (they need rospy)."""
import ast
import os

from lab3_testing.paths import SCRIPTS


def script_constant(script, name):
    """Read a constant assigned at the top level of a script, without importing it."""
    with open(os.path.join(SCRIPTS, script)) as f:
        tree = ast.parse(f.read())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, 'id', None) == name
                                                for t in node.targets):
            return ast.literal_eval(node.value)
    raise AssertionError('%s has no %s' % (script, name))
