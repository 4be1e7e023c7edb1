# Copyright 2026 Inverse dynamics learner maintainers
#
# Redistribution and use in source and binary forms, with or without
# modification, are permitted provided that the following conditions are met:
#
#    * Redistributions of source code must retain the above copyright
#      notice, this list of conditions and the following disclaimer.
#
#    * Redistributions in binary form must reproduce the above copyright
#      notice, this list of conditions and the following disclaimer in the
#      documentation and/or other materials provided with the distribution.
#
#    * Neither the name of the Inverse dynamics learner maintainers nor the names of its
#      contributors may be used to endorse or promote products derived from
#      this software without specific prior written permission.
#
# THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS"
# AND ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE
# IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE
# ARE DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDER OR CONTRIBUTORS BE
# LIABLE FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR
# CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF
# SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS
# INTERRUPTION) HOWEVER CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN
# CONTRACT, STRICT LIABILITY, OR TORT (INCLUDING NEGLIGENCE OR OTHERWISE)
# ARISING IN ANY WAY OUT OF THE USE OF THIS SOFTWARE, EVEN IF ADVISED OF THE
# POSSIBILITY OF SUCH DAMAGE.

"""
Check the ROS 2 packaging without ROS: package.xml, setup.py and a real colcon build.

The colcon tests build the package with Debian's colcon and colcon-ros into a temporary
directory (plain install, no symlinks) and check the install tree that `ros2 run` and
`ros2 launch` rely on. They skip when colcon is absent, unless INVDYN_REQUIRE_ROS_TOOLS=1
(set by .ci/run after tools/ci_ros_checks.sh), in which case a missing tool is a failure.
The package.xml and dependency tests need nothing but the standard library.
"""

import ast
import configparser
import filecmp
import importlib.util
import json
import os
import pathlib
import py_compile
import re
import subprocess
import sys
import types
from xml.etree import ElementTree

import pytest
from ros_tools import find_executable, missing_tool

PACKAGE = 'inverse_dynamics_learner'
REPO = pathlib.Path(__file__).resolve().parents[1]
EXECUTABLES = ('puma_sim', 'learner', 'controller')
#: ... and the one-process graph of all three (the launch file's default)
INSTALLED = (*EXECUTABLES, 'graph')
FIRST_PARTY = frozenset({'inverse_dynamics_learner', 'sim_node'})

# Issue 6: exec_depends by their rosdep keys, and the ament linters as test_depends.
REQUIRED_EXEC_DEPENDS = frozenset({
    'rclpy', 'sensor_msgs', 'std_msgs', 'std_srvs', 'trajectory_msgs', 'diagnostic_msgs',
    'rosgraph_msgs', 'launch', 'launch_ros', 'ros2bag', 'rosbag2_storage_mcap',
    'python3-numpy', 'pinocchio',
    # issue 10: every node imports rosbags (and mcap_ros2) at start
    'python3-rosbags-pip', 'mcap-ros2-support',
})
REQUIRED_TEST_DEPENDS = frozenset({
    'ament_copyright', 'ament_flake8', 'ament_pep257', 'python3-pytest',
})

# Imported top-level module -> (rosdep key for package.xml, pip requirement for setup.py).
# None means: not available that way (ROS packages are not on PyPI; mcap, zstandard and lz4
# have no rosdep key of their own: mcap-ros2-support's pip install brings mcap, see docs/ros.md).
MODULE_DEPENDENCIES = {
    'numpy': ('python3-numpy', 'numpy'),
    'scipy': ('python3-scipy', 'scipy'),
    'pinocchio': ('pinocchio', 'pin'),
    'matplotlib': ('python3-matplotlib', 'matplotlib'),
    'ruamel': ('python3-ruamel.yaml', 'ruamel.yaml'),
    'yaml': ('python3-yaml', 'pyyaml'),
    'mcap': (None, 'mcap'),  # a pip dependency of mcap-ros2-support
    'mcap_ros2': ('mcap-ros2-support', 'mcap-ros2-support'),
    'rosbags': ('python3-rosbags-pip', 'rosbags'),
    'zstandard': (None, 'zstandard'),
    'lz4': (None, 'lz4'),
    'numba': ('python3-numba', 'numba'),
    'threadpoolctl': (None, 'threadpoolctl'),
    'rclpy': ('rclpy', None),
    'launch': ('launch', None),
    'launch_ros': ('launch_ros', None),
    'ament_index_python': ('ament_index_python', None),
    'rosbag2_py': ('rosbag2_py', None),
    'builtin_interfaces': ('builtin_interfaces', None),
    'rcl_interfaces': ('rcl_interfaces', None),
}
ROS_INTERFACE_PACKAGE = re.compile(r'^[a-z][a-z0-9_]*_(msgs|srvs|interfaces)$')
ROSDEP_KEY = re.compile(r'^[a-z0-9][a-z0-9_.+-]*$')


def _tool_env(tmp: pathlib.Path) -> dict[str, str]:
    """Return an environment for the Debian tools: no venv paths, no user colcon defaults."""
    env = {k: v for k, v in os.environ.items()
           if k not in {'PYTHONPATH', 'PYTHONHOME', 'VIRTUAL_ENV', 'COLCON_DEFAULTS_FILE'}}
    env['COLCON_HOME'] = str(tmp / 'colcon_home')  # empty: no symlink-install from defaults
    return env


def _parse_package_xml(path: pathlib.Path = REPO / 'package.xml') -> ElementTree.Element:
    """Parse package.xml and return its root element."""
    return ElementTree.parse(path).getroot()


def _tag_texts(root: ElementTree.Element, tag: str) -> list[str]:
    """Return the stripped texts of the direct children named `tag`, in file order."""
    return [(el.text or '').strip() for el in root.findall(tag)]


def _setup_keywords() -> dict[str, object]:
    """
    Return the literal keyword arguments of the setup() call in setup.py, without running it.

    Module-level names bound to literals (like package_name) are resolved; other expressions
    (glob calls) are left out.
    """
    tree = ast.parse((REPO / 'setup.py').read_text(encoding='utf-8'))
    names: dict[str, object] = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target = node.targets[0]
            try:
                if isinstance(target, ast.Name):
                    names[target.id] = ast.literal_eval(node.value)
            except ValueError:
                continue
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'setup':
            keywords: dict[str, object] = {}
            for kw in node.keywords:
                if isinstance(kw.value, ast.Name) and kw.value.id in names:
                    keywords[kw.arg] = names[kw.value.id]
                    continue
                try:
                    keywords[kw.arg] = ast.literal_eval(kw.value)
                except ValueError:
                    continue
            return keywords
    raise AssertionError('setup.py has no setup(...) call')


def _requirement_name(requirement: str) -> str:
    """Return the normalised distribution name of a PEP 508 requirement string."""
    match = re.match(r'\s*([A-Za-z0-9][A-Za-z0-9._-]*)', requirement)
    assert match, f'unparsable requirement {requirement!r}'
    return re.sub(r'[-_.]+', '-', match.group(1)).lower()


def _imported_top_level_modules(paths: list[pathlib.Path]) -> dict[str, set[str]]:
    """Return {top-level module: {files importing it}} for absolute imports in the files."""
    modules: dict[str, set[str]] = {}
    for path in paths:
        tree = ast.parse(path.read_text(encoding='utf-8'), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split('.')[0]
                modules.setdefault(top, set()).add(str(path.relative_to(REPO)))
    return modules


def _installed_python_files() -> list[pathlib.Path]:
    """Return the package's runtime Python files: both packages and the launch files."""
    files = []
    for package in sorted(FIRST_PARTY):
        files.extend(sorted((REPO / package).rglob('*.py')))
    files.extend(sorted((REPO / 'launch').glob('*.py')))
    return files


# --------------------------------------------------------------------------- package.xml


def test_package_xml_is_format_3_with_metadata_matching_setup_py():
    """package.xml is a format-3 manifest whose name, version and license match setup.py."""
    root = _parse_package_xml()
    setup = _setup_keywords()
    assert root.tag == 'package'
    assert root.get('format') == '3'
    assert _tag_texts(root, 'name') == [PACKAGE]
    assert setup['name'] == PACKAGE
    assert _tag_texts(root, 'version') == [setup['version']]
    assert re.fullmatch(r'\d+\.\d+\.\d+', setup['version'])
    assert _tag_texts(root, 'license') == [setup['license']]
    assert _tag_texts(root, 'description')[0]
    maintainers = root.findall('maintainer')
    assert maintainers and all(m.get('email') and (m.text or '').strip() for m in maintainers)
    export = root.find('export')
    assert export is not None and _tag_texts(export, 'build_type') == ['ament_python']


def test_package_xml_declares_issue_6_dependencies_by_rosdep_keys():
    """All exec_depends of issue 6 and the ament linters are declared, each key once."""
    root = _parse_package_xml()
    exec_depends = _tag_texts(root, 'exec_depend') + _tag_texts(root, 'depend')
    test_depends = _tag_texts(root, 'test_depend')
    assert REQUIRED_EXEC_DEPENDS <= set(exec_depends), \
        f'missing exec_depend: {sorted(REQUIRED_EXEC_DEPENDS - set(exec_depends))}'
    assert REQUIRED_TEST_DEPENDS <= set(test_depends), \
        f'missing test_depend: {sorted(REQUIRED_TEST_DEPENDS - set(test_depends))}'
    every_key = exec_depends + test_depends + _tag_texts(root, 'build_depend')
    assert len(every_key) == len(set(every_key)), 'a dependency is listed twice'
    assert all(ROSDEP_KEY.match(key) for key in every_key), every_key


def test_package_xml_is_valid_for_catkin_pkg(tmp_path):
    """catkin_pkg (the parser colcon-ros uses) accepts package.xml without warnings."""
    python = '/usr/bin/python3'
    script = (
        'import json, sys\n'
        'from catkin_pkg.package import parse_package\n'
        'warnings = []\n'
        'package = parse_package(sys.argv[1], warnings=warnings)\n'
        'package.validate(warnings=warnings)\n'
        'print(json.dumps({"name": package.name, "format": package.package_format,\n'
        '    "exec": [d.name for d in package.exec_depends],\n'
        '    "test": [d.name for d in package.test_depends], "warnings": warnings}))\n'
    )
    probe = subprocess.run([python, '-c', 'import catkin_pkg'], env=_tool_env(tmp_path),
                           capture_output=True) if os.access(python, os.X_OK) else None
    if probe is None or probe.returncode != 0:
        missing_tool(f'catkin_pkg is not importable by {python}')
    result = subprocess.run([python, '-c', script, str(REPO / 'package.xml')],
                            env=_tool_env(tmp_path), capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    parsed = json.loads(result.stdout)
    root = _parse_package_xml()
    assert parsed['name'] == PACKAGE
    assert parsed['format'] == 3
    assert sorted(parsed['exec']) == sorted(
        _tag_texts(root, 'exec_depend') + _tag_texts(root, 'depend'))
    assert sorted(parsed['test']) == sorted(_tag_texts(root, 'test_depend'))
    assert parsed['warnings'] == []


def test_every_third_party_import_is_declared_for_ros_and_pip():
    """
    Each imported third-party module is declared in package.xml and/or setup.py.

    ROS packages (rclpy, *_msgs, launch...) need an exec_depend; PyPI libraries need an
    install_requires entry, and an exec_depend too when they have a rosdep key. An import
    this test does not know must be added to MODULE_DEPENDENCIES.
    """
    root = _parse_package_xml()
    exec_depends = set(_tag_texts(root, 'exec_depend') + _tag_texts(root, 'depend'))
    install_requires = {_requirement_name(r) for r in _setup_keywords()['install_requires']}
    problems = []
    imported = _imported_top_level_modules(_installed_python_files())
    for module, files in sorted(imported.items()):
        if module in sys.stdlib_module_names or module in FIRST_PARTY or module == '__future__':
            continue
        if module in MODULE_DEPENDENCIES:
            rosdep_key, requirement = MODULE_DEPENDENCIES[module]
        elif ROS_INTERFACE_PACKAGE.match(module):
            rosdep_key, requirement = module, None
        else:
            problems.append(f'{module} (imported in {sorted(files)}): unknown dependency; '
                            'add it to MODULE_DEPENDENCIES')
            continue
        if rosdep_key is not None and rosdep_key not in exec_depends:
            problems.append(f'{module}: add <exec_depend>{rosdep_key}</exec_depend> to '
                            f'package.xml (imported in {sorted(files)})')
        if requirement is not None and _requirement_name(requirement) not in install_requires:
            problems.append(f'{module}: add {requirement!r} to install_requires in setup.py '
                            f'(imported in {sorted(files)})')
    assert not problems, '\n'.join(problems)


def test_setup_py_declares_console_scripts_and_ament_data_files():
    """setup.py declares the three ROS executables and setup.cfg installs them to lib/<pkg>."""
    setup = _setup_keywords()
    scripts = dict(
        entry.replace(' ', '').split('=', 1) for entry in setup['entry_points']['console_scripts'])
    assert set(INSTALLED) <= set(scripts), scripts
    for target in (scripts[name] for name in INSTALLED):
        module, _, function = target.partition(':')
        assert module.split('.')[0] in FIRST_PARTY and module.endswith('_node') and function
    cfg = configparser.ConfigParser()
    cfg.read(REPO / 'setup.cfg')
    assert cfg['develop']['script_dir'] == '$base/lib/' + PACKAGE
    assert cfg['install']['install_scripts'] == '$base/lib/' + PACKAGE
    assert (REPO / 'resource' / PACKAGE).is_file()


# --------------------------------------------------------------------------- colcon build


@pytest.fixture(scope='module')
def colcon_install(tmp_path_factory) -> pathlib.Path:
    """Build the package with colcon into a temporary directory; return the install prefix."""
    colcon = find_executable('colcon')
    base = tmp_path_factory.mktemp('colcon')
    (base / 'colcon_home').mkdir()
    before = sorted(p.name for p in REPO.iterdir())
    cmd = [colcon, '--log-base', str(base / 'log'), 'build',
           '--base-paths', str(REPO),
           '--build-base', str(base / 'build'),
           '--install-base', str(base / 'install'),
           '--event-handlers', 'console_direct+']
    result = subprocess.run(cmd, cwd=base, env=_tool_env(base), capture_output=True, text=True,
                            timeout=180)
    output = result.stdout + result.stderr
    assert result.returncode == 0, 'colcon build failed:\n' + output[-6000:]
    assert f'Finished <<< {PACKAGE}' in output, \
        f'colcon did not build {PACKAGE} (package.xml not recognised?):\n{output[-6000:]}'
    after = sorted(p.name for p in REPO.iterdir())
    new_entries = sorted(set(after) - set(before))
    assert after == before, f'colcon build wrote into the source tree: {new_entries}'
    return base / 'install' / PACKAGE


def test_colcon_treats_package_as_ament_python(colcon_install):
    """colcon-ros built it as ament_python: AMENT_PREFIX_PATH hook, run deps from package.xml."""
    share = colcon_install / 'share' / PACKAGE
    assert (share / 'hook' / 'ament_prefix_path.dsv').is_file()
    assert (share / 'hook' / 'pythonpath.dsv').is_file()
    run_deps = (colcon_install / 'share' / 'colcon-core' / 'packages' / PACKAGE).read_text()
    root = _parse_package_xml()
    declared = set(_tag_texts(root, 'exec_depend') + _tag_texts(root, 'depend'))
    assert set(filter(None, run_deps.strip().split(':'))) == declared


@pytest.mark.parametrize('executable', INSTALLED)
def test_console_script_installed_where_ros2_run_finds_it(colcon_install, executable):
    """lib/<pkg>/<exe> exists, is executable and is a Python script; nothing goes to bin/."""
    script = colcon_install / 'lib' / PACKAGE / executable
    assert script.is_file(), f'missing {script}'
    assert os.access(script, os.X_OK)
    first_line = script.read_text(encoding='utf-8').splitlines()[0]
    assert first_line.startswith('#!') and 'python' in first_line
    assert not (colcon_install / 'bin' / executable).exists()


@pytest.mark.parametrize('executable', INSTALLED)
def test_console_script_target_is_an_installed_main(colcon_install, executable):
    """The entry point of each executable names an installed module defining that function."""
    entry_points = sorted(colcon_install.glob('lib/python3*/site-packages/*.egg-info/'
                                              'entry_points.txt'))
    assert len(entry_points) == 1, entry_points
    parser = configparser.ConfigParser()
    parser.read(entry_points[0])
    module, _, function = parser['console_scripts'][executable].strip().partition(':')
    site_packages = entry_points[0].parent.parent
    module_file = site_packages.joinpath(*module.split('.')).with_suffix('.py')
    assert module_file.is_file(), \
        f'{executable}: module {module} is not installed ({module_file.name} missing)'
    tree = ast.parse(module_file.read_text(encoding='utf-8'))
    defined = {node.name for node in tree.body if isinstance(node, ast.FunctionDef)}
    assert function in defined, f'{module} does not define {function}()'


def test_python_packages_installed_without_tests(colcon_install):
    """Both top-level packages are installed with every module; test/ and bench/ are not."""
    site_packages = sorted(colcon_install.glob('lib/python3*/site-packages'))
    assert len(site_packages) == 1
    for package in FIRST_PARTY:
        sources = {p.relative_to(REPO) for p in (REPO / package).rglob('*.py')}
        installed = {p.relative_to(site_packages[0])
                     for p in (site_packages[0] / package).rglob('*.py')}
        assert sources and sources <= installed, sorted(map(str, sources - installed))
    assert not (site_packages[0] / 'test').exists()
    assert not (site_packages[0] / 'bench').exists()


def test_share_holds_package_xml_launch_and_config(colcon_install):
    """share/<pkg> holds package.xml, the launch file and every config file, byte for byte."""
    share = colcon_install / 'share' / PACKAGE
    assert filecmp.cmp(REPO / 'package.xml', share / 'package.xml', shallow=False)
    launch_file = 'launch/asterisk.launch.py'
    assert filecmp.cmp(REPO / launch_file, share / launch_file, shallow=False)
    config_sources = sorted((REPO / 'config').glob('*.yaml')) + sorted(
        (REPO / 'config').glob('*.urdf'))
    assert any(p.suffix == '.yaml' for p in config_sources), 'config/ has no .yaml file'
    assert (REPO / 'config' / 'puma560.urdf') in config_sources, 'config/puma560.urdf missing'
    for source in config_sources:
        installed = share / 'config' / source.name
        assert installed.is_file(), f'not installed: config/{source.name}'
        assert filecmp.cmp(source, installed, shallow=False)


def test_ament_index_marks_the_package(colcon_install):
    """The ament resource index marker makes `ros2 pkg list` and FindPackageShare see it."""
    marker = (colcon_install / 'share' / 'ament_index' / 'resource_index' / 'packages'
              / PACKAGE)
    assert marker.is_file()


# --------------------------------------------------------------------------- launch file

LAUNCH_FILE = REPO / 'launch' / 'asterisk.launch.py'
LAUNCH_ARGUMENTS = {'single_process', 'params_file', 'use_sim_time', 'record', 'bag_dir'}
LAUNCH_MODULES = ('launch', 'launch.actions', 'launch.conditions', 'launch.launch_description',
                  'launch.substitutions', 'launch_ros', 'launch_ros.actions',
                  'launch_ros.parameter_descriptions', 'launch_ros.substitutions')


class _Recorded:
    """A stand-in for a launch class: remembers its constructor arguments, compares by them."""

    def __init__(self, *args, **kwargs) -> None:
        self.args = args
        self.kwargs = kwargs

    def __eq__(self, other: object) -> bool:
        return (type(self) is type(other) and self.args == other.args
                and self.kwargs == other.kwargs)

    __hash__ = None

    def __repr__(self) -> str:
        return f'{type(self).__qualname__}(*{self.args!r}, **{self.kwargs!r})'


def _fake_module(name: str) -> types.ModuleType:
    """Return a module whose every attribute is a _Recorded subclass named module.attribute."""
    module = types.ModuleType(name)
    classes: dict[str, type] = {}

    def __getattr__(attr: str) -> type:  # noqa: N807 (PEP 562 module hook)
        if attr.startswith('__'):
            raise AttributeError(attr)
        if attr not in classes:
            classes[attr] = type(attr, (_Recorded,), {'__qualname__': f'{name}.{attr}'})
        return classes[attr]

    module.__getattr__ = __getattr__
    module.__path__ = []  # a package, so that submodule imports resolve through sys.modules
    return module


def _load_launch_file() -> types.ModuleType:
    """Import launch/asterisk.launch.py as a module (with whatever launch is in sys.modules)."""
    spec = importlib.util.spec_from_file_location('asterisk_launch', LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _kind(obj: object) -> str:
    """Return the qualified fake class name of a recorded launch object ('' for others)."""
    return type(obj).__qualname__ if isinstance(obj, _Recorded) else ''


def test_launch_file_compiles_and_imports_only_launch_and_stdlib(tmp_path):
    """The launch file byte-compiles and imports nothing but launch, launch_ros and stdlib."""
    py_compile.compile(str(LAUNCH_FILE), cfile=str(tmp_path / 'launch.pyc'), doraise=True)
    imported = _imported_top_level_modules([LAUNCH_FILE])
    assert set(imported) - set(sys.stdlib_module_names) <= {'launch', 'launch_ros'}, imported


def test_launch_description_starts_the_graph_or_three_nodes_and_the_recorder(monkeypatch):
    """With a recording stand-in for the launch API, the description has the specified parts."""
    for name in LAUNCH_MODULES:
        monkeypatch.setitem(sys.modules, name, _fake_module(name))
    module = _load_launch_file()
    description = module.generate_launch_description()
    assert _kind(description) == 'launch.launch_description.LaunchDescription'
    (entities,) = description.args
    config = sys.modules['launch.substitutions'].LaunchConfiguration

    declared = {e.args[0]: e.kwargs for e in entities
                if _kind(e) == 'launch.actions.DeclareLaunchArgument'}
    assert set(declared) == LAUNCH_ARGUMENTS
    assert all(kwargs.get('description') for kwargs in declared.values())
    share = sys.modules['launch_ros.substitutions'].FindPackageShare(PACKAGE)
    join = sys.modules['launch.substitutions'].PathJoinSubstitution
    assert declared['params_file']['default_value'] == join([share, 'config', 'asterisk.yaml'])
    for flag, default in (('use_sim_time', 'false'), ('record', 'true'),
                          ('single_process', 'true')):
        assert declared[flag]['default_value'] == default
        assert sorted(declared[flag]['choices']) == ['false', 'true']
    assert not (pathlib.Path.cwd() / declared['bag_dir']['default_value']).exists()

    conditions = sys.modules['launch.conditions']
    all_nodes = [e for e in entities if _kind(e) == 'launch_ros.actions.Node']
    # single_process:=true (default): the graph executable, which holds all three nodes (a
    # name= would rename all of them); false: the three executables
    (one,) = [n for n in all_nodes if n.kwargs['executable'] == 'graph']
    assert one.kwargs['condition'] == conditions.IfCondition(config('single_process'))
    assert 'name' not in one.kwargs and one.kwargs['package'] == PACKAGE
    assert one.kwargs['parameters'] == [config('params_file')]
    assert one.kwargs['additional_env']['OPENBLAS_NUM_THREADS'] == '1'
    nodes = [n for n in all_nodes if n is not one]
    assert sorted(n.kwargs['executable'] for n in nodes) == sorted(EXECUTABLES)
    sim_time = sys.modules['launch_ros.parameter_descriptions'].ParameterValue(
        config('use_sim_time'), value_type=bool)
    for node in nodes:
        assert node.kwargs['condition'] == conditions.UnlessCondition(config('single_process'))
        assert node.kwargs['package'] == PACKAGE
        assert node.kwargs['name'] == node.kwargs['executable']
        # puma_sim publishes /clock, so it never follows it (issue 10, item 6)
        own_time = False if node.kwargs['executable'] == 'puma_sim' else sim_time
        assert node.kwargs['parameters'] == [config('params_file'), {'use_sim_time': own_time}]
        assert node.kwargs['additional_env']['OPENBLAS_NUM_THREADS'] == '1'

    (recorder,) = [e for e in entities if _kind(e) == 'launch.actions.ExecuteProcess']
    # log times in simulation time, like the stamps and the runner's logs
    assert recorder.kwargs['cmd'] == ['ros2', 'bag', 'record', '-s', 'mcap', '-a',
                                      '--use-sim-time', '-o', config('bag_dir')]
    assert recorder.kwargs['condition'] == sys.modules['launch.conditions'].IfCondition(
        config('record'))
    assert len(entities) == len(declared) + len(all_nodes) + 1


def test_launch_default_params_file_exists_with_a_section_per_node():
    """config/asterisk.yaml exists and has a ros__parameters section for each launched node."""
    yaml = pytest.importorskip('ruamel.yaml')
    path = REPO / 'config' / 'asterisk.yaml'
    assert path.is_file(), 'config/asterisk.yaml, the default params_file of the launch file, ' \
        'is missing'
    sections = yaml.YAML(typ='safe').load(path.read_text(encoding='utf-8'))
    for executable in EXECUTABLES:
        assert executable in sections or f'/{executable}' in sections, \
            f'no {executable}: section in {path.name}'
        section = sections.get(executable, sections.get(f'/{executable}'))
        assert 'ros__parameters' in section


def test_launch_description_with_real_launch():
    """On a machine with ROS 2, the real launch API accepts the description."""
    pytest.importorskip('launch_ros')
    launch = pytest.importorskip('launch')
    if not hasattr(launch, 'LaunchDescription'):  # the repository's launch/ directory
        pytest.skip('the ROS 2 launch package is not installed')
    module = _load_launch_file()
    description = module.generate_launch_description()
    assert isinstance(description, launch.LaunchDescription)
    names = {a.name for a in description.get_launch_arguments()}
    assert names == LAUNCH_ARGUMENTS
    text = launch.LaunchIntrospector().format_launch_description(description)
    for word in (*EXECUTABLES, 'ros2', 'mcap'):
        assert word in text
