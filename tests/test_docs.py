"""The documentation is part of the contract: every hook documented with its exact
signature (and tested), the generated pages complete, the commands shown real, and
``mkdocs build --strict`` passing."""

from __future__ import annotations

import ast
import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from sphkit.cli import COMMANDS, main
from sphkit.contract.components import CATEGORIES

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
GUIDE = DOCS / "plugin-guide.md"


def _gen():
    spec = importlib.util.spec_from_file_location("sphkit_docs_gen", DOCS / "gen.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def gen():
    return _gen()


def hookspecs() -> dict[str, str]:
    """Every hook of sphkit/contract/hookspecs.py and its signature as written there."""
    tree = ast.parse((ROOT / "sphkit" / "contract" / "hookspecs.py").read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and any(
            isinstance(d, ast.Name) and d.id == "hookspec" or isinstance(d, ast.Call) and getattr(d.func, "id", "") == "hookspec"
            for d in node.decorator_list
        ):
            returns = f" -> {ast.unparse(node.returns)}" if node.returns else ""
            out[node.name] = f"{node.name}({ast.unparse(node.args)}){returns}"
    return out


# -- hooks ------------------------------------------------------------------------------


def test_there_are_hooks_to_document():
    assert "sphkit_register" in hookspecs()


def test_every_hook_is_documented_with_its_exact_signature():
    text = GUIDE.read_text()
    documented = set(re.findall(r"^### `(sphkit_\w+)`", text, flags=re.M))
    specs = hookspecs()
    assert documented == set(specs), "the hooks section of docs/plugin-guide.md must list exactly the hookspecs"
    for name, signature in specs.items():
        assert signature in text, f"docs/plugin-guide.md must show `{signature}`"


def test_every_hook_has_a_test():
    tests = [p.read_text() for p in (ROOT / "tests").glob("test_*.py") if p.name != "test_docs.py"]
    for name in hookspecs():
        assert any(name in t for t in tests), f"no test mentions the hook {name}"


def test_the_kit_declarations_and_skeletons_are_documented():
    from sphkit.testing.conformance import DECLARATIONS
    from sphkit.scaffold import SKELETON_CATEGORIES

    text = GUIDE.read_text()
    for name in DECLARATIONS:
        assert f"`{name}`" in text, name
    assert "sphkit plugins new NAME --category C" in text
    for category in SKELETON_CATEGORIES:
        assert f"`{category}`" in text


# -- generated pages -----------------------------------------------------------------------


def test_the_catalogue_lists_every_component_and_parameter(gen):
    from sphkit.contract.registry import params_schema
    from sphkit.testing.plugins import discoverable

    page = gen.catalogue_page()
    with discoverable(ROOT / "plugins" / "sphkit-extras"):
        import sphkit

        entries = [e for e in sphkit.build_registry().entries() if e.provider.split(":")[0] in ("sphkit", "sphkit-extras")]
    assert {e.name for e in entries} >= {"cubic_spline", "tait", "wendland_c6", "morris_laminar", "pefrl"}
    for entry in entries:
        assert f"### `{entry.name}`" in page, entry.name
        for row in params_schema(entry.component):
            assert f"| `{row['name']}` |" in page, (entry.name, row["name"])


def test_the_study_reference_has_every_key(gen):
    from pydantic import BaseModel

    from sphkit.study.model import StudyDocument

    page = gen.study_reference_page()
    seen = set()
    todo = [StudyDocument]
    while todo:
        model = todo.pop()
        if model in seen:
            continue
        seen.add(model)
        assert f"## `{model.__name__}`" in page
        for name, info in model.model_fields.items():
            assert f"| `{name}` |" in page, (model.__name__, name)
            todo += [m for m in gen._models_in(info.annotation) if issubclass(m, BaseModel)]


def test_the_cli_page_has_every_command(gen):
    page = gen.cli_page()
    for cmd in COMMANDS:
        assert f"## `sphkit {' '.join(cmd.words)}`" in page


def test_the_commands_the_docs_show_exist():
    import doc_runner

    words = {cmd.words for cmd in COMMANDS}
    shown = 0
    for path in [*doc_runner.PAGES, ROOT / "plugins" / "sphkit-extras" / "README.md"]:
        for block in re.findall(r"```bash\n(.*?)```", path.read_text(), flags=re.S):
            for tokens in doc_runner.sphkit_commands(block):
                if tokens[:1] == ["--version"]:
                    continue
                shown += 1
                assert tuple(tokens[:1]) in words or tuple(tokens[:2]) in words, f"{path.name}: `sphkit {' '.join(tokens)}`"
    assert shown > 10


def test_the_validation_page_has_sections_for_the_numbers():
    text = (DOCS / "validation.md").read_text()
    sections = re.findall(r"<!-- numbers: (\w+)", text)
    assert {"paper_elliptical_drop", "extras_drop", "kernel_moments"} <= set(sections)
    assert text.count("<!-- /numbers -->") == len(sections)


# -- sphkit study schema ---------------------------------------------------------------------


def test_study_schema_lists_the_components_and_their_parameters(capsys):
    assert main(["study", "schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    kernels = schema["$defs"]["kernel_component"]["anyOf"]
    assert "cubic_spline" in kernels[0]["enum"]
    tait = next(f for f in schema["$defs"]["eos_component"]["anyOf"] if f.get("title") == "tait")
    assert {"name", "B", "c0", "gamma"} <= set(tait["properties"]) and tait["additionalProperties"] is False
    assert schema["properties"]["scheme"] == {"$ref": "#/$defs/SchemeConfig"}
    assert schema["$defs"]["SchemeConfig"]["properties"]["kernel"]["$ref"] == "#/$defs/kernel_component"


def test_study_schema_validates_the_shipped_studies_read_by_plain_pyyaml(tmp_path):
    """Any YAML tool reads the shipped studies as sphkit does: plain ``yaml.safe_load`` (YAML
    1.1, where ``285.714e6`` would be a string) and jsonschema accept every one."""
    import jsonschema
    import yaml

    from sphkit.study import read_yaml
    from sphkit.testing.plugins import discoverable

    out = tmp_path / "study.schema.json"
    with discoverable(ROOT / "plugins" / "sphkit-extras"):
        assert main(["study", "schema", "--output", str(out)]) == 0
    validator = jsonschema.Draft202012Validator(json.loads(out.read_text()))
    jsonschema.Draft202012Validator.check_schema(validator.schema)
    files = [*sorted((ROOT / "studies").glob("*.yaml")), *sorted((ROOT / "plugins" / "sphkit-extras" / "studies").glob("*.yaml"))]
    assert len(files) >= 9
    for path in files:
        plain = yaml.safe_load(path.read_text())
        assert plain == read_yaml(path), f"{path.name}: plain PyYAML reads it differently from sphkit"
        assert [e.json_path for e in validator.iter_errors(plain)] == [], path.name
    study = yaml.safe_load((ROOT / "studies" / "paper_elliptical_drop.yaml").read_text())
    study["scheme"]["eos"]["Bee"] = 1.0
    assert [e.json_path for e in validator.iter_errors(study)] == ["$.scheme.eos"]
    study["scheme"]["eos"] = {"name": "tait", "B": "285.714e6"}  # what YAML 1.1 makes of 285.714e6
    assert [e.json_path for e in validator.iter_errors(study)] == ["$.scheme.eos"]


# -- the build ------------------------------------------------------------------------------


def test_mkdocs_build_strict(tmp_path):
    pytest.importorskip("mkdocs", reason="mkdocs is in the test extra: pip install -e '.[test]'")
    site = tmp_path / "site"
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--config-file", str(ROOT / "mkdocs.yml"), "--site-dir", str(site)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    for page in ("index.html", "catalogue/index.html", "study-reference/index.html", "plugin-guide/index.html", "cli/index.html"):
        assert (site / page).is_file(), page
    assert "wendland_c6" in (site / "catalogue" / "index.html").read_text()


def test_the_generated_pages_in_docs_are_up_to_date(gen):
    """The copies in docs/ (for readers of the repository, whose links point at them) are
    what docs/gen.py generates now."""
    assert gen.stale_pages() == [], "generated pages in docs/ are out of date: run `python docs/gen.py`"


def test_a_stale_generated_page_is_seen(gen, tmp_path):
    for name, make in gen.PAGES.items():
        (tmp_path / name).write_text(make())
    assert gen.stale_pages(tmp_path) == []
    (tmp_path / "cli.md").write_text(gen.cli_page().replace("## `sphkit study run`", "## `sphkit study go`"))
    (tmp_path / "catalogue.md").unlink()
    assert gen.stale_pages(tmp_path) == ["catalogue.md", "cli.md"]
    assert gen.main(["--check", "--output", str(tmp_path)]) == 1


def test_every_category_has_a_section_in_the_catalogue(gen):
    import sphkit

    page = gen.catalogue_page()
    registry = sphkit.build_registry()
    for category in CATEGORIES:
        if registry.names(category):
            assert f"## {category}" in page


# -- every code block of README.md and docs/ runs --------------------------------------------------


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    """The doc runner's workspace, with the tiny stand-in of the paper study already run
    (by the README's main command, minus the install)."""
    import doc_runner

    folder = doc_runner.make_workspace(tmp_path_factory.mktemp("docs") / "ws")
    block = doc_runner.Block(ROOT / "README.md", 0, "bash", "sphkit study run studies/paper_elliptical_drop.yaml --workers 2 --no-progress\n")
    doc_runner.run_bash(block, folder)
    return folder


def _pages():
    import doc_runner

    return [pytest.param(p, id=str(p.relative_to(ROOT))) for p in doc_runner.PAGES]


@pytest.mark.parametrize("page", _pages())
def test_every_code_block_of_the_page_runs(page, workspace):
    import doc_runner

    done = doc_runner.run_page(page, workspace, {cmd.words for cmd in COMMANDS})
    blocks = doc_runner.blocks(page)
    assert len(done) == len(blocks)


def test_the_marking_of_blocks_that_do_not_run_is_rare_and_known():
    import doc_runner

    every = [b for page in doc_runner.PAGES for b in doc_runner.blocks(page)]
    not_run = [b for b in every if b.not_run is not None]
    reasons = {b.not_run.split(" ")[0] for b in not_run}
    assert reasons <= {"install", "long", "synopsis", "signature", "main-command", "test-command"}, reasons
    assert len(not_run) < len(every) / 2, [b.where for b in not_run]
    readme = [b for b in doc_runner.blocks(ROOT / "README.md") if b.not_run and b.not_run.startswith(("main-command", "test-command"))]
    assert len(readme) == 2  # the two commands .ci/run reads


def test_the_runner_fails_on_a_broken_example(tmp_path, workspace):
    import doc_runner

    page = tmp_path / "page.md"
    page.write_text("```python\nimport sphkit\nsphkit.open_results('results/paper_elliptical_drop').summary['no_such_column']\n```\n")
    with pytest.raises(KeyError, match="no_such_column"):
        doc_runner.run_page(page, workspace, {cmd.words for cmd in COMMANDS})
    page.write_text("<!-- not-run: long -->\n```bash\nsphkit study runn studies/paper_elliptical_drop.yaml\n```\n")
    with pytest.raises(AssertionError, match="sphkit study runn"):
        doc_runner.run_page(page, workspace, {cmd.words for cmd in COMMANDS})
    page.write_text("<!-- not-run: long -->\n```bash\nsphkit study run studies/no_such_study.yaml\n```\n")
    with pytest.raises(AssertionError, match="no_such_study.yaml does not exist"):
        doc_runner.run_page(page, workspace, {cmd.words for cmd in COMMANDS})
    page.write_text("```yaml\nscheme: {eos: {name: tait, B: 285.714e6}}\n```\n")
    with pytest.raises(AssertionError, match="plain PyYAML reads this block differently"):
        doc_runner.run_page(page, workspace, {cmd.words for cmd in COMMANDS})


def test_the_case_ids_the_api_page_shows_are_real():
    import sphkit

    ids = {c.id for c in sphkit.load_study(ROOT / "studies" / "paper_elliptical_drop.yaml").cases()}
    shown = set(re.findall(r"\b[a-z_]+-(?:random|lattice)_[\w.]+-[0-9a-f]{8}\b", (DOCS / "python_api.md").read_text()))
    assert shown and shown <= ids, shown - ids
