"""The package's name and the student's JMBAG in it: the rules, written once.

The package is ``lab3_<JMBAG>``, the JMBAG a student's 10-digit number. Task 3 c) asks for
the beam at index j, the JMBAG's last two digits plus 100. The answer sheet, the
screenshots, the rename tool and the submission check all read these from here.
"""
import re
from typing import Optional

from lab3_0036465831.errors import Lab3Error

PREFIX = 'lab3_'
JMBAG_DIGITS = 10
JMBAG_PATTERN = '[0-9]{%d}' % JMBAG_DIGITS
PACKAGE_PATTERN = re.escape(PREFIX) + '(' + JMBAG_PATTERN + ')'

_NAME = re.compile(r'<name>\s*([^<\s]+)\s*</name>')


def is_jmbag(text) -> bool:
    """Return whether ``text`` is a JMBAG: exactly 10 digits."""
    return isinstance(text, str) and re.fullmatch(JMBAG_PATTERN, text) is not None


def check_jmbag(jmbag) -> str:
    """Return the JMBAG unchanged; raise Lab3Error unless it is exactly 10 digits."""
    if not is_jmbag(jmbag):
        raise Lab3Error('JMBAG must be exactly %d digits, got %r' % (JMBAG_DIGITS, jmbag))
    return jmbag


def package_for(jmbag: str) -> str:
    """Return the package name ``lab3_<JMBAG>`` of a JMBAG (checked)."""
    return PREFIX + check_jmbag(jmbag)


def is_package_name(name: str) -> bool:
    """Return whether ``name`` is ``lab3_`` and a 10-digit JMBAG."""
    return re.fullmatch(PACKAGE_PATTERN, name or '') is not None


def jmbag_from_package(name: str) -> str:
    """Return the JMBAG in a package name ``lab3_<JMBAG>``; Lab3Error for any other name."""
    match = re.fullmatch(PACKAGE_PATTERN, name or '')
    if not match:
        raise Lab3Error('package name %r is not %s<JMBAG> (a JMBAG is %d digits)'
                        % (name, PREFIX, JMBAG_DIGITS))
    return match.group(1)


def j_of(jmbag: str) -> int:
    """Return j, the JMBAG's last two digits plus 100 (Task 3 c))."""
    return int(check_jmbag(jmbag)[-2:]) + 100


def name_in_package_xml(xml_text: str) -> Optional[str]:
    """Return the ``<name>`` of a package.xml's text, or None when it has none."""
    match = _NAME.search(xml_text)
    return match.group(1) if match else None


def package_name(package_xml: str) -> str:
    """Return the ``<name>`` of a package.xml file.

    Raises:
        Lab3Error: the file cannot be read or names no package.
    """
    try:
        with open(package_xml, encoding='utf-8') as stream:
            name = name_in_package_xml(stream.read())
    except OSError as err:
        raise Lab3Error('cannot read %s: %s' % (package_xml, err.strerror)) from err
    except UnicodeDecodeError as err:
        raise Lab3Error('cannot read %s: not UTF-8 text' % package_xml) from err
    if name is None:
        raise Lab3Error('%s has no <name>' % package_xml)
    return name
