"""mypyc build of the RAPS model modules, shared by the setup.py of raps_plant, raps_bms and raps_controller.

Each setup.py runs this file by its path (``../mypyc_modules.py`` from the package folder, where
colcon runs setup.py) and calls :func:`compiled_modules`.
"""
import os
import sys


def compiled_modules(package, modules):
    """mypyc extensions of ``package``'s model modules, or none (then they install as plain Python).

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
    target = os.path.join(build_base, 'mypyc')
    # --ignore-missing-imports: PyYAML has no type information (its import is typed Any).
    return mypycify(['--ignore-missing-imports', '--cache-dir', os.path.join(target, 'mypy_cache')]
                    + [f'{package}/{name}.py' for name in modules],
                    target_dir=target, group_name=package)
