"""The documentation site: the API reference covers every public name, and the site builds in strict mode.

The coverage check reads the sources and docs/api/*.md (no extra needed); the build needs the ``docs``
extra (MkDocs, Material, mkdocstrings) and skips cleanly without it.
"""

import ast
import importlib.util
import os
import re
import subprocess
import sys
import zlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "refimpl"
API = ROOT / "docs" / "api"


def modules():
    """{dotted name: parsed source} of every public module of refimpl (no ``_private`` or ``__main__``)."""
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if any(part.startswith("_") for part in parts):
            continue
        found[".".join(parts)] = ast.parse(path.read_text(encoding="utf-8"))
    return found


def exports(tree):
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "__all__" for t in node.targets):
            return list(ast.literal_eval(node.value))
    return None


def imported(module, tree):
    """{name: the module it is imported from} for the module's ``from .x import name`` statements."""
    package = (
        module
        if (PACKAGE / Path(*module.split(".")[1:]) / "__init__.py").exists()
        else module.rpartition(".")[0]
    )
    names = {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
            source = f"{base}.{node.module}" if node.module else base
            for alias in node.names:
                names[alias.asname or alias.name] = source
    return names


def documented_modules():
    return set(
        re.findall(
            r"^::: ([\w.]+)$", "\n".join(p.read_text(encoding="utf-8") for p in API.glob("*.md")), re.M
        )
    )


def canonical(module, name, trees):
    """Where ``module.name`` is defined: re-exports followed to the module that defines the name."""
    while name not in _defined(trees[module]):
        module = imported(module, trees[module]).get(name)
        assert module in trees, f"cannot follow {name} to its definition"
    return module


def _defined(tree):
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for target in targets:
                elements = target.elts if isinstance(target, ast.Tuple) else [target]
                names |= {t.id for t in elements if isinstance(t, ast.Name)}
    return names


def public_names():
    """Every (module, name) of a module's ``__all__`` (refimpl.__all__ included), at its definition."""
    trees = modules()
    return {
        (canonical(module, name, trees), name)
        for module, tree in trees.items()
        for name in exports(tree) or []
    }


def test_every_public_module_has_its_section_in_the_reference():
    missing = set(modules()) - documented_modules()
    assert not missing, f"add these modules to a page of docs/api/: {sorted(missing)}"
    stale = documented_modules() - set(modules())
    assert not stale, f"docs/api/ names modules that do not exist: {sorted(stale)}"


def test_every_public_name_appears_in_the_api_reference():
    trees, documented = modules(), documented_modules()
    for module, name in public_names():
        assert module in documented, f"{module}.{name}: its module has no section in docs/api/"
        assert name in (exports(trees[module]) or []), (
            f"{module}.{name} is exported elsewhere, not by its module"
        )
    assert (
        "refimpl.training_config",
        "TrainingConfig",
    ) in public_names()  # refimpl.__all__ followed to its home


def load(name):
    spec = importlib.util.spec_from_file_location(name, API / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_anchors_mark_each_equation_once_and_each_register_entry():
    hook = load("anchors")
    table = "\n".join(
        [
            "| (5), §III-A | η | f |",
            "| (6)–(7), §III-A | ASRP | g |",
            "| (3) iterated | x |",
            "| (3), §II-C | y |",
        ]
    )
    marked = hook._equation_anchors(table).split("\n")
    assert marked[0].startswith("| [](){#eq-5}(5)") and marked[1].startswith(
        "| [](){#eq-6}[](){#eq-7}(6)–(7)"
    )
    assert marked[2].startswith("| [](){#eq-3}(3) iterated") and marked[3] == "| (3), §II-C | y |"
    page = type("Page", (), {"file": type("File", (), {"src_uri": "ambiguities.md"})()})()
    assert (
        hook.on_page_markdown("### A-005 — The three readings", page)
        == "[](){#a-005}\n### A-005 — The three readings"
    )


@pytest.mark.optional("docs")
def test_docstring_citations_become_links():
    links = load("griffe_links")
    text = "Eq. (5), §III-A; eqs. (8)–(10) and A-050 – A-057; not ``eq. (3)`` in code\n    A-001 (code block)"
    assert links._outside_code(text, links._cite) == (
        "[Eq. (5)][eq-5], §III-A; eqs. [(8)][eq-8]–[(10)][eq-10] and [A-050][a-050] – [A-057][a-057]; "
        "not ``eq. (3)`` in code\n    A-001 (code block)"
    )


def inventory(path):
    """The object names of a Sphinx inventory (objects.inv, version 2) as mkdocstrings writes it."""
    data = path.read_bytes()
    body = zlib.decompress(data.split(b"\n", 4)[4]).decode()
    return {line.split(" ", 1)[0] for line in body.splitlines()}


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    env = os.environ | {"PYTHONPATH": str(ROOT), "NO_MKDOCS_2_WARNING": "1"}
    command = [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)]
    done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
    return out


@pytest.mark.optional("docs")
def test_the_site_builds_in_strict_mode_with_every_page(site):
    for page in ("index", "tutorial", "equations", "ambiguities", "api/index", "api/cli", "404"):
        assert (site / f"{page}.html").is_file(), page
    html = (site / "api" / "completion.html").read_text(encoding="utf-8")
    assert 'href="../equations.html#eq-12"' in html and 'href="../ambiguities.html#a-005' in html
    assert html.count('<details class="mkdocstrings-source">') >= 5, "the source (show_source: true)"
    prose = re.sub(r'<details class="mkdocstrings-source">.*?</details>', "", html, flags=re.DOTALL)
    assert ":func:`" not in prose and ":class:`" not in prose


RESOURCE = re.compile(
    r"""<(?:script|img|iframe|link|source)\b[^>]*\b(?:src|href)=["']?(?:https?:)?//""", re.IGNORECASE
)


@pytest.mark.optional("docs")
def test_the_site_loads_nothing_from_the_network(site):
    pages = sorted(site.rglob("*.html"))
    assert len(pages) > 20
    for page in pages:
        text = page.read_text(encoding="utf-8")
        assert not RESOURCE.search(text), f"{page.relative_to(site)} loads {RESOURCE.search(text).group(0)}"
        assert "fonts.googleapis" not in text and "fonts.gstatic" not in text, "theme.font: false"


def local_links(page):
    text = page.read_text(encoding="utf-8")
    for link in re.findall(r'(?:href|src)="([^"#?]+)[^"]*"', text):
        if not re.match(r"[a-z]+:", link):
            yield link


@pytest.mark.optional("docs")
def test_the_404_page_and_every_page_link_within_the_site_from_disk(site):
    for page in (site / "404.html", site / "index.html", site / "api" / "show.html", site / "tutorial.html"):
        links = list(local_links(page))
        assert links and not [link for link in links if link.startswith("/")], f"{page.name}: absolute links"
        broken = [link for link in links if not (page.parent / link).resolve().exists()]
        assert not broken, f"{page.relative_to(site)} links to missing files: {broken[:5]}"


@pytest.mark.optional("docs")
def test_the_api_reference_pages_are_small_and_internals_stand_apart(site):
    pages = re.findall(r"^::: ([\w.]+)$", (API / "conformance.md").read_text(encoding="utf-8"), re.M)
    assert not [m for m in pages if re.search(r"\.(cases|neutral|ties|worker|generate)\b", m)]
    for page in API.glob("*.md"):
        n = len(re.findall(r"^::: ", page.read_text(encoding="utf-8"), re.M))
        small = 13 if page.name == "conformance-cases.md" else 8  # one small module per vector file
        assert n <= small, f"{page.name} documents {n} modules: split it"


@pytest.mark.optional("docs")
def test_the_built_reference_renders_every_public_name(site):
    rendered = inventory(site / "objects.inv")
    missing = sorted(f"{m}.{n}" for m, n in public_names() if f"{m}.{n}" not in rendered)
    assert not missing, f"not rendered in the API reference: {missing}"


@pytest.mark.optional("docs", "browser")
@pytest.mark.parametrize("name", ["tutorial.html", "404.html", "api/show.html"])
def test_a_browser_opens_the_site_from_disk_without_the_network(site, tmp_path, name):
    from browser import Page, chromium

    chromium()
    page = Page(tmp_path / "profile")
    try:
        page.call("Network.enable")
        page.call("Page.enable")
        page.call("Page.navigate", url=(site / name).as_uri())
        page.wait_for("Page.loadEventFired")
        page.evaluate("new Promise(done => setTimeout(done, 500))")
        sent = [e["params"] for e in page.events if e.get("method") == "Network.requestWillBeSent"]
        failed = [e["params"] for e in page.events if e.get("method") == "Network.loadingFailed"]
    finally:
        page.close()
    urls = {request["request"]["url"] for request in sent}
    assert urls and all(url.startswith(("file://", "data:", "blob:")) for url in urls), sorted(urls)
    missing = {r["request"]["url"] for f in failed for r in sent if r["requestId"] == f["requestId"]}
    search = (site / "search" / "search_index.js").as_uri()  # Material's search needs a server (README)
    assert missing <= {search}, missing
    if name == "tutorial.html":
        assert (site / "replay-25x8.html").as_uri() in urls, "the tutorial embeds the replay"
