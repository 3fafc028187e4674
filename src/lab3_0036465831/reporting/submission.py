"""The submission archive: the assignment's checklist, building the zip, checking one.

The archive must hold exactly one folder, the Catkin package lab3_<JMBAG>, with the files
the assignment's "Assignment submission" section lists (scripts in scripts/, RViz
configurations in rviz/, bags in bags/, images and the answers in media/), what the package
needs to build and run (package.xml, CMakeLists.txt, msg/, launch files, setup.py and the
src/ library the scripts import, in all its subfolders, the Stage world), and nothing else:
no build or devel folder, no archive inside, no duplicate files, no generated data beyond
the listed bags. :func:`build` puts exactly that into ``<package>.zip`` (the sources
present in the listed folders; build trees, data/, tests, tools and caches stay out);
:func:`check_archive` reports each problem of an archive on its own line, naming the item.
"""
import fnmatch
import hashlib
import os
import posixpath
import re
import stat
import tempfile
import zipfile

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.output_file import atomic_output
from lab3_0036465831.reporting import package_info

# What the assignment asks for, in the package's folders: (pattern, what it is).
# Each pattern must match at least one file of the archive.
REQUIRED = [
    ('package.xml', 'the package manifest'),
    ('CMakeLists.txt', 'the build file'),
    ('msg/ChaserStatus.msg', 'the ChaserStatus message (Task 1 iv)'),
    ('scripts/process_turtle_chase.py', 'the chase bag script (Task 1)'),
    ('bags/chase_second_turtle*_processed.bag', 'a processed second-turtle chase bag (Task 1)'),
    ('bags/chase_mouse*_processed.bag', 'a processed mouse chase bag (Task 1)'),
    ('scripts/trajectory_visualization.py', 'the trajectory node (Task 2)'),
    ('scripts/laserscan_to_points.py', 'the laser scan node (Task 4)'),
    ('scripts/laserscan_to_points_task3.py', 'the Task 3 copy of the laser scan node'),
    ('media/map_fer.png', 'the FER map screenshot (Task 4 h)'),
    ('media/map_stage.png', 'the Stage map screenshot (Task 4 h)'),
    ('bags/stage_exploration_*.bag', 'the Stage exploration bag (Task 4 h)'),
    ('rviz/lab3.rviz', 'the RViz configuration (Task 4 f)'),
    ('rviz/lab3_stage.rviz', 'the RViz configuration for Stage (Task 4 h)'),
    ('media/answers.md', 'the written answers'),
    ('launch/*.launch', 'the launch files'),
    ('setup.py', 'the Python setup the scripts\' library needs'),
    ('src/%(pkg)s/__init__.py', 'the library the scripts import'),
]

# What else may be in the package: the sources it needs to build and run.
ALLOWED = [
    'README.md',
    'msg/*.msg',
    'launch/*.launch',
    'scripts/*.py',
    'src/%(pkg)s/**/*.py',
    'media/answers.pdf',
    'media/*.png',
    'worlds/*',
]

# Never in a submission, whatever the name (checked on every path component).
FORBIDDEN_DIRS = {'build', 'devel', 'install', 'logs', '.ws', '.git', '__pycache__',
                  '.pytest_cache', 'data', '.catkin_tools'}
FORBIDDEN_SUFFIXES = ('.zip', '.tar', '.tgz', '.gz', '.bz2', '.xz', '.7z', '.rar', '.pyc',
                      '.active', '.orig.bag', '~')

# Topics each kind of bag must hold, exactly (assignment Task 1 v and Task 4 h).
PROCESSED_TOPICS = {'/chaser/pose', '/chaser/status'}
PNG_MAGIC = b'\x89PNG\r\n\x1a\n'
BAG_MAGIC = b'#ROSBAG V2.0'


class SubmissionError(Lab3Error):
    """The archive cannot be read at all, or cannot be built."""


def _patterns(patterns, pkg):
    return [p % {'pkg': pkg} for p in patterns]


def match_path(name, pattern):
    """Tell whether an archive path matches a pattern; ``*`` stays within one folder.

    ``DIR/**/PATTERN`` matches PATTERN in DIR and in any of its subfolders.
    """
    if '/**/' in pattern:
        top, leaf = pattern.split('/**/', 1)
        folder, _, base = name.rpartition('/')
        return ((folder == top or folder.startswith(top + '/'))
                and fnmatch.fnmatchcase(base, leaf))
    return (name.count('/') == pattern.count('/')) and fnmatch.fnmatchcase(name, pattern)


def _cmake_requirements(cmake_text):
    """Return the paths CMakeLists.txt installs by name (scripts and directories)."""
    needed = []
    for block in re.findall(r'catkin_install_python\s*\((.*?)\)', cmake_text, re.S):
        needed += [w for w in block.split() if not w.isupper() and '$' not in w]
    for block in re.findall(r'install\s*\(\s*DIRECTORY(.*?)DESTINATION', cmake_text, re.S):
        needed += [w.rstrip('/') + '/' for w in block.split()]
    for block in re.findall(r'add_message_files\s*\((.*?)\)', cmake_text, re.S):
        needed += ['msg/' + w for w in block.split() if w.endswith('.msg')]
    return needed


def _launch_references(launch_text, pkg):
    """Return the package sources a launch file names as $(find pkg)/path.

    Paths into data/ (generated inputs) and bags/ (recording prefixes) are not sources and
    are left out.
    """
    found = re.findall(r'\$\(find\s+%s\)/([^"\'\s<>]+)' % re.escape(pkg), launch_text)
    return [p for p in found if p.split('/', 1)[0] not in ('data', 'bags')]


def _bag_topics(data, name='it'):
    """Return the topics of a bag given as bytes, or None when rosbag is not importable.

    Every message is read and deserialized with rosbag, so that a bag the grader's rosbag
    cannot read whole is found here; a bag without an index (its recorder was stopped) is
    one too: rosbag refuses it until bag_recover.py has written it anew.

    Raises:
        ValueError: rosbag cannot read the bag; the text names it as ``name``.
    """
    try:
        from lab3_0036465831.ros_io import bagio
    except ImportError:
        return None
    with tempfile.TemporaryDirectory(prefix='lab3_check_') as folder:
        path = os.path.join(folder, 'submitted.bag')
        with open(path, 'wb') as stream:
            stream.write(data)
        try:
            with bagio.open_bag(path) as bag:
                for _ in bag.read_messages():
                    pass
                return set(bag.get_type_and_topic_info().topics)
        except Lab3Error as err:
            raise ValueError(str(err).replace(path, name)) from err


def check_archive(path, check_bag_topics=True):
    """Check the archive at path; return (problems, file count, package name)."""
    try:
        archive = zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as err:
        raise SubmissionError('cannot read %s as a zip archive: %s' % (path, err)) from err
    problems = []
    with archive:
        infos = [i for i in archive.infolist() if not i.is_dir()]
        names = [i.filename for i in infos]
        tops = {n.split('/', 1)[0] for n in archive.namelist()}
        if len(tops) != 1 or any('/' not in n for n in names):
            return (['layout: the archive must hold exactly one folder, the Catkin package '
                     '(found at the top: %s)' % ', '.join(sorted(tops))], len(names), None)
        top = tops.pop()
        if not package_info.is_package_name(top):
            problems.append('layout: the package folder %r is not %s<%d-digit JMBAG>'
                            % (top, package_info.PREFIX, package_info.JMBAG_DIGITS))
        base = os.path.splitext(os.path.basename(path))[0]
        if base != top:
            problems.append('name: the archive %s.zip does not match its package %s'
                            % (base, top))
        rel = {}
        for info in infos:
            name = info.filename
            inner = name[len(top) + 1:]
            if name.startswith('/') or '..' in name.split('/') or '\\' in name:
                problems.append('unsafe path: %s' % name)
                continue
            if inner in rel:
                problems.append('duplicate: %s is in the archive twice' % inner)
            rel[inner] = info
        xml = archive.read(top + '/package.xml').decode('utf-8', 'replace') \
            if 'package.xml' in rel else ''
        pkg = package_info.name_in_package_xml(xml) or top
        if xml and pkg != top:
            problems.append('name: package.xml names %s but the folder is %s' % (pkg, top))

        # Forbidden things first, so that they are not reported again as "extra".
        bad = set()
        for inner in rel:
            parts = inner.split('/')
            hit = FORBIDDEN_DIRS.intersection(parts[:-1])
            if hit:
                problems.append('forbidden: %s (a %s folder does not belong in a submission)'
                                % (inner, sorted(hit)[0]))
                bad.add(inner)
            elif inner.endswith(FORBIDDEN_SUFFIXES):
                problems.append('forbidden: %s (no archive or temporary file inside)' % inner)
                bad.add(inner)

        required = [(p % {'pkg': pkg}, what) for p, what in REQUIRED]
        allowed = _patterns(ALLOWED, pkg) + [p for p, _ in required]
        for pattern, what in required:
            if not any(match_path(n, pattern) for n in rel):
                problems.append('missing: %s (%s)' % (pattern, what))
        for inner in sorted(rel):
            if inner not in bad and not any(match_path(inner, p) for p in allowed):
                problems.append('extra: %s (not in the submission checklist)' % inner)

        digests = {}
        for inner in sorted(rel):
            data = archive.read(rel[inner])
            if data and inner not in bad:
                digests.setdefault(hashlib.sha256(data).hexdigest(), []).append(inner)
            problems += _check_content(inner, rel[inner], data, check_bag_topics)
            if inner == 'CMakeLists.txt':
                for need in _cmake_requirements(data.decode('utf-8', 'replace')):
                    if need.endswith('/'):
                        ok = any(n.startswith(need) for n in rel)
                    else:
                        ok = need in rel
                    if not ok:
                        problems.append('missing: %s (CMakeLists.txt installs it)' % need)
            if inner.startswith('launch/') and inner.endswith('.launch'):
                for need in _launch_references(data.decode('utf-8', 'replace'), pkg):
                    if need not in rel and not any(n.startswith(need.rstrip('/') + '/')
                                                   for n in rel):
                        problems.append('missing: %s (%s refers to it)' % (need, inner))
        for same in digests.values():
            if len(same) > 1:
                problems.append('duplicate: %s have the same content' % ' and '.join(same))
    return problems, len(names), top


def _check_content(inner, info, data, check_bag_topics):
    """Check one file's content and mode; return its problems."""
    problems = []
    if inner.startswith('scripts/') and inner.endswith('.py'):
        mode = info.external_attr >> 16
        if not mode & stat.S_IXUSR:
            problems.append('mode: %s is not executable (chmod +x)' % inner)
        if not data.startswith(b'#!/usr/bin/env python3'):
            problems.append('shebang: %s does not start with #!/usr/bin/env python3' % inner)
    if inner.endswith('.png') and not data.startswith(PNG_MAGIC):
        problems.append('broken: %s is not a PNG image' % inner)
    if inner.endswith('.bag'):
        if not data.startswith(BAG_MAGIC):
            problems.append('broken: %s is not a ROS bag' % inner)
            return problems
        if not check_bag_topics:
            return problems
        try:
            topics = _bag_topics(data, inner)
        except ValueError as err:
            problems.append('broken: %s' % err)
            return problems
        name = posixpath.basename(inner)
        if topics is None:
            pass
        elif name.endswith('_processed.bag') and topics != PROCESSED_TOPICS:
            problems.append('content: %s holds topics %s, not exactly %s'
                            % (inner, sorted(topics), sorted(PROCESSED_TOPICS)))
        elif name.startswith('stage_exploration') and (
                len(topics) != 2 or '/tf' not in topics):
            problems.append('content: %s holds topics %s, not only /tf and the LaserScan '
                            'topic' % (inner, sorted(topics)))
    return problems


# Folders never walked into.
SKIP_DIRS = FORBIDDEN_DIRS | {'test', 'tools', 'bench', 'mk', '.ci'}


def select_files(root, pkg):
    """Return the package's relative paths that belong in the submission, sorted."""
    patterns = _patterns([p for p, _ in REQUIRED] + ALLOWED, pkg)
    chosen = []
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d not in SKIP_DIRS and not d.startswith('.'))
        for name in files:
            full = os.path.join(folder, name)
            rel = os.path.relpath(full, root).replace(os.sep, '/')
            if os.path.islink(full) or name.endswith(FORBIDDEN_SUFFIXES):
                continue
            if any(match_path(rel, p) for p in patterns):
                chosen.append(rel)
    return sorted(chosen)


def build(root, out_dir):
    """Write out_dir/<package>.zip from the package at root; return (path, file count)."""
    pkg = package_info.package_name(os.path.join(root, 'package.xml'))
    files = select_files(root, pkg)
    if not files:
        raise SubmissionError('nothing to put into the archive from %s' % root)
    os.makedirs(out_dir, exist_ok=True)
    target = os.path.join(out_dir, pkg + '.zip')
    with atomic_output(target) as tmp:
        with zipfile.ZipFile(tmp, 'w', zipfile.ZIP_DEFLATED) as archive:
            for rel in files:
                full = os.path.join(root, rel)
                info = zipfile.ZipInfo.from_file(full, '%s/%s' % (pkg, rel))
                # Keep the executable bit, drop group/other write bits.
                mode = stat.S_IMODE(os.stat(full).st_mode) & 0o755 | 0o644
                info.external_attr = (stat.S_IFREG | mode) << 16
                compress = zipfile.ZIP_STORED if rel.endswith(('.bag', '.png')) \
                    else zipfile.ZIP_DEFLATED
                info.compress_type = compress
                with open(full, 'rb') as f:
                    archive.writestr(info, f.read())
    return target, len(files)
