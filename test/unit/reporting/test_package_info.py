"""reporting.package_info: the package name lab3_<JMBAG>, the 10-digit JMBAG and j."""
import os

import pytest

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.reporting import package_info
from lab3_testing.paths import REPO as TOP


@pytest.mark.parametrize('jmbag, j', [('0036465831', 131), ('0012345600', 100),
                                      ('9999999999', 199)])
def test_j_is_the_last_two_digits_plus_100(jmbag, j):
    assert package_info.j_of(jmbag) == j
    assert package_info.jmbag_from_package(package_info.package_for(jmbag)) == jmbag


@pytest.mark.parametrize('jmbag', ['123', '00364658310', '003646583x', '', ' 0036465831',
                                   '٠٠٣٦٤٦٥٨٣١', None])
def test_only_ten_ascii_digits_make_a_jmbag(jmbag):
    assert not package_info.is_jmbag(jmbag)
    with pytest.raises(Lab3Error, match='exactly 10 digits'):
        package_info.j_of(jmbag)
    with pytest.raises(Lab3Error, match='exactly 10 digits'):
        package_info.package_for(jmbag)


@pytest.mark.parametrize('name', ['lab2_0036465831', 'lab3_003646583', 'lab3_0036465831x',
                                  'lab3_', 'xlab3_0036465831'])
def test_other_names_are_not_package_names(name):
    assert not package_info.is_package_name(name)
    with pytest.raises(Lab3Error, match='not lab3_<JMBAG>'):
        package_info.jmbag_from_package(name)


def test_the_name_comes_from_package_xml(tmp_path):
    name = package_info.package_name(os.path.join(TOP, 'package.xml'))
    assert package_info.is_package_name(name)
    assert os.path.isdir(os.path.join(TOP, 'src', name))
    assert package_info.name_in_package_xml('<package>\n  <name> lab3_0012345678 </name>') \
        == 'lab3_0012345678'
    assert package_info.name_in_package_xml('<package/>') is None
    (tmp_path / 'package.xml').write_text('<package></package>')
    with pytest.raises(Lab3Error, match='has no <name>'):
        package_info.package_name(str(tmp_path / 'package.xml'))
    with pytest.raises(Lab3Error, match='cannot read'):
        package_info.package_name(str(tmp_path / 'missing.xml'))
