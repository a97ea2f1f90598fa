"""mypyc build of the RAPS model modules, shared by the setup.py of raps_core, raps_plant, raps_bms and
raps_controller.

Each setup.py runs this file by its path (``../mypyc_modules.py`` from the package folder, where
colcon runs setup.py) and calls :func:`compiled_modules`.

Every package's compiled modules form one mypyc group (a shared library ``<package>__mypyc`` plus a
shim per module, installed in that package's own prefix). The signal classes of raps_core, which
every model builds and reads each step, and their row writers are their own group (raps_core's
``COMPILED``, :data:`SIGNALS_PACKAGE`). A model package's build hands mypyc that group as a second
group of the same build, so the models read and build the signals as native classes (struct fields,
unboxed floats, direct constructor calls through raps_core's export table); only the package's own
group is compiled and installed, and at run time it links to raps_core's library. Without that
second group mypyc sees the signals as plain Python classes: every field read is a generic attribute
lookup and every float is boxed.
The same way a package may link to other model packages' groups (``links``: raps_controller's
in-process loop calls the plant's and the BMS's components natively); their module lists are read
from those packages' setup.py (``COMPILED``), so the two builds agree on each group's export table.
"""
import os
import sys

# The package that owns the signal classes; its group (the modules of its COMPILED) every model links.
SIGNALS_PACKAGE = 'raps_core'


def _group_paths(package, modules, package_dir):
    return [os.path.join(package_dir, package, f'{name}.py') for name in modules]


def compiled_list(package):
    """The modules ``package``'s build compiles: the ``COMPILED`` list of its setup.py next to this
    package's, else the compiled modules installed with it (a ``.py`` with its extension beside)."""
    import ast
    import importlib.util
    setup_py = os.path.join('..', package, 'setup.py')
    if os.path.isfile(setup_py):
        with open(setup_py, encoding='utf-8') as source:
            tree = ast.parse(source.read(), setup_py)
        for node in tree.body:
            if (isinstance(node, ast.Assign) and len(node.targets) == 1
                    and isinstance(node.targets[0], ast.Name) and node.targets[0].id == 'COMPILED'):
                return package, list(ast.literal_eval(node.value))
        raise RuntimeError(f'{setup_py} has no COMPILED list')
    spec = importlib.util.find_spec(package)
    for location in (spec.submodule_search_locations or []) if spec is not None else []:
        names = sorted(name.split('.')[0] for name in os.listdir(location)
                       if name.endswith('.so') and '__mypyc' not in name)
        if names:
            return package, [name for name in names if os.path.isfile(os.path.join(location, f'{name}.py'))]
    raise RuntimeError(f'neither ../{package}/setup.py nor an installed {package}: build {package} first')


def _signal_sources(package, modules):
    """A linked group's source files (the signals, another model package's): those of the package's
    folder next to this package's (colcon's base path src/), else those installed with it (a
    workspace that builds this package against an installed one). The same files the package's own
    build compiled, so the two builds agree on the group's export table."""
    beside = _group_paths(package, modules, os.path.join('..', package))
    if all(os.path.isfile(path) for path in beside):
        return beside
    import importlib.util
    spec = importlib.util.find_spec(package)
    for location in (spec.submodule_search_locations or []) if spec is not None else []:
        installed = [os.path.join(location, f'{name}.py') for name in modules]
        if all(os.path.isfile(path) for path in installed):
            return installed
    raise RuntimeError(f'the sources of {package} ({", ".join(modules)}) are neither in ../{package} '
                       f'nor installed: build {package} first')


def _fresh_cache(cache, sources):
    """mypy's cache folder, emptied when any source of the build differs from the last build's.

    mypyc's incremental build from a cache of other sources fails on a changed compiled class
    (``emit_undefined_attr_check``: ValueError "value is not in list", even after a comment-only edit
    of vehicle_dynamics.py), so the cache serves only a rebuild of identical sources.
    """
    import hashlib
    import shutil
    digest = hashlib.sha256()
    for path in sources:
        with open(path, 'rb') as source:
            digest.update(path.encode() + b'\0' + source.read() + b'\0')
    stamp = os.path.join(cache, 'sources.sha256')
    try:
        with open(stamp, encoding='ascii') as previous:
            same = previous.read() == digest.hexdigest()
    except OSError:
        same = False
    if not same:
        shutil.rmtree(cache, ignore_errors=True)
        os.makedirs(cache)
        with open(stamp, 'w', encoding='ascii') as current:
            current.write(digest.hexdigest())
    return cache


def compiled_modules(package, modules, links=()):
    """mypyc extensions of ``package``'s model modules, or none (then they install as plain Python).

    ``links``: (package, modules) of other packages' groups that these modules call natively
    (:func:`compiled_list`); the signals' group is always linked.

    scripts/setup installs mypy into .venv before colcon builds, so the in-process engine and the nodes
    run the compiled modules; the same source runs interpreted where mypyc is missing or RAPS_MYPYC=0.
    Only a build runs mypyc: colcon also evaluates this file to read the package's metadata. The C
    sources and mypy's cache go under setup.py's --build-base, away from the source tree.
    """
    args = sys.argv[1:]
    building = {'build', 'build_ext', 'install', 'bdist_wheel'} & set(args)
    if os.environ.get('RAPS_MYPYC', '1') == '0' or not building:
        return []
    try:
        from mypyc.build import mypycify
    except ImportError:
        print(f'{package}: mypyc is not installed; installing plain Python modules', file=sys.stderr)
        return []
    build_base = 'build'
    for i, arg in enumerate(args):
        if arg == '--build-base' and i + 1 < len(args):
            build_base = args[i + 1]
        elif arg.startswith('--build-base='):
            build_base = arg.split('=', 1)[1]
    # Not the 'mypyc' folder of a build with one group per package and no shared signal group: mypy's
    # cache does not record the group layout, so such a folder would give back C built for the other
    # layout (a raps_core library without the export table the model groups link to).
    target = os.path.join(build_base, 'mypyc_groups')
    own = _group_paths(package, modules, '.')
    groups = [(own, package)]
    for other, other_modules in reversed([compiled_list(SIGNALS_PACKAGE), *links]):
        if other != package:
            groups.insert(0, (_signal_sources(other, other_modules), other))
    sources = [path for paths, _ in groups for path in paths]
    cache = _fresh_cache(os.path.join(target, 'mypy_cache'), sources)
    # --ignore-missing-imports: PyYAML has no type information (its import is typed Any).
    options = ['--ignore-missing-imports', '--cache-dir', cache] + sources
    try:
        extensions = mypycify(options, target_dir=target, separate=groups)
    except ValueError as err:
        # The same incremental-build failure as in _fresh_cache, after a change in a module the sources
        # import but do not compile (raps_core.willans for the genset): build once more from no cache.
        print(f'{package}: mypyc failed from its cache ({err!r}); building again without it', file=sys.stderr)
        import shutil
        shutil.rmtree(cache, ignore_errors=True)
        cache = _fresh_cache(cache, sources)
        extensions = mypycify(options, target_dir=target, separate=groups)
    # Only this package's group is built here; a linked group is its own package's, installed there.
    return [ext for ext in extensions if ext.name.split('.')[0].split('__mypyc')[0] == package]
