#!/usr/bin/env python3
"""Write the answer sheet media/answers.md from fer-bc-ground-floor.bag and the JMBAG.

Usage: python3 tools/make_answers.py [--bag data/fer-bc-ground-floor.bag]
           [--jmbag 0036465831] [--stage-bag bags/stage_exploration_....bag]
           [--output media/answers.md] [--scan-topic TOPIC]

The JMBAG defaults to the one in the package name (package.xml: lab3_<JMBAG>). The Stage
answers come from the newest bags/stage_exploration*.bag when there is one, else from
stage_ros's conventions. Run it through the workspace:
`bash tools/rosenv python3 tools/make_answers.py`.
"""
import argparse
import os
import sys

from lab3_0036465831.reporting import answers, bag_facts
from lab3_0036465831.cli import run_command
from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.output_file import atomic_output

TOP = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
# The pictures of the two tf trees beside the sheet (make tf-trees draws them).
FER_PICTURE = 'tf_tree_fer.png'
STAGE_PICTURE = 'tf_tree_stage.png'


def make(bag_path: str, output: str, jmbag: str = None, stage_bag: str = None,
         package_xml: str = os.path.join(TOP, 'package.xml'), scan_topic: str = None) -> str:
    """Compute the answers and write them to ``output``; return the text.

    ``scan_topic`` picks the LaserScan topic of a bag that has several.
    """
    package = answers.package_name(package_xml)
    if jmbag is None:
        jmbag = answers.jmbag_from_package(package)
    j = answers.j_of(jmbag)
    fer = bag_facts.read_bag_facts(bag_path, j, scan_topic)
    # The sheet names the recording's folder, not its dated name: re-recording the same
    # Stage setup leaves the sheet as it is.
    source = '`%s`' % os.path.basename(stage_bag) if stage_bag else None
    if stage_bag is None:
        stage_bag = bag_facts.find_stage_bag(os.path.join(TOP, 'bags'))
        source = 'the stage_exploration bag in `bags/`'
    stage_picture = STAGE_PICTURE
    if stage_bag is None:
        stage = bag_facts.stage_conventions()
        source = "stage_ros's conventions (there is no stage_exploration bag yet)"
        stage_picture = None
    else:
        stage = bag_facts.read_bag_facts(stage_bag, 1)
    text = answers.render(package, jmbag, fer, stage, source, FER_PICTURE, stage_picture)
    with atomic_output(output) as tmp_path:
        with open(tmp_path, 'w', encoding='utf-8') as stream:
            stream.write(text)
    return text


def main(argv=None) -> int:
    """Parse the command line, write the sheet, say where on stderr."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--bag', default=os.path.join(TOP, 'data', 'fer-bc-ground-floor.bag'),
                        help='the FER bag')
    parser.add_argument('--jmbag', default=None,
                        help='the JMBAG (default: from the package name lab3_<JMBAG>)')
    parser.add_argument('--stage-bag', default=None,
                        help='a Stage recording (default: newest bags/stage_exploration*.bag)')
    parser.add_argument('--output', default=os.path.join(TOP, 'media', 'answers.md'),
                        help='the answer sheet to write')
    parser.add_argument('--scan-topic', default=None,
                        help="the bag's LaserScan topic (needed when it has several)")
    args = parser.parse_args(argv)
    try:
        make(args.bag, args.output, args.jmbag, args.stage_bag, scan_topic=args.scan_topic)
    except Lab3Error as err:
        print('make_answers.py: %s' % err, file=sys.stderr)
        return 1
    print('make_answers.py: wrote %s' % args.output, file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(run_command(main, 'make_answers.py'))
