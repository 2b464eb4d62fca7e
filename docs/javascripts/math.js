// Math marked by pymdownx.arithmatex (generic mode: \( \) inline, \[ \] display), drawn by
// the KaTeX in assets/vendor/katex (no network). Material's instant navigation replaces the
// page body without a reload: document$ emits each new body.
(function () {
  function render(root) {
    root.querySelectorAll(".arithmatex").forEach(function (el) {
      if (el.dataset.katex) return
      var tex = el.textContent.trim()
      var display = tex.startsWith("\\[")
      if (tex.startsWith("\\(") || display) tex = tex.slice(2, -2)
      katex.render(tex, el, { displayMode: display, throwOnError: false })
      el.dataset.katex = "1"
    })
  }
  if (typeof document$ !== "undefined") {
    document$.subscribe(function (doc) { render(doc.body) })
  } else {
    document.addEventListener("DOMContentLoaded", function () { render(document.body) })
  }
})()
