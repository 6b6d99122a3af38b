// Search result snippets: the article's own text, without the theme's buttons and menus
// (which read "Settings Light Dark ..." as text), without the explorers' scripts and with
// math as readable text (the page's HTML holds TeX source: simple formulas are spelled in
// Unicode, "\alpha h(x)" as "α h(x)"; what cannot be spelled shows as "…").
//
// Sphinx fetches every result's page to cut its snippet (120 pages, 9 MB for a common
// word). Here a page is fetched only when its result comes near the screen, and once for
// all results on the same page.
(function () {
  "use strict";
  const CHROME = [
    ".headerlink", "script", "style", "button", "nav", "noscript",
    ".bd-header-article", ".header-article-items", ".prev-next-area", ".bd-sidebar-secondary",
    ".theme-switch-button", ".dropdown", ".sphx-glr-download-link-note",
    ".sphx-glr-footer", ".cbfdocs-explorer", ".toctree-wrapper",
  ];
  const GREEK = {
    alpha: "α", beta: "β", gamma: "γ", delta: "δ", epsilon: "ε", varepsilon: "ε",
    zeta: "ζ", eta: "η", theta: "θ", lambda: "λ", mu: "μ", nu: "ν", xi: "ξ", pi: "π",
    rho: "ρ", sigma: "σ", tau: "τ", phi: "φ", varphi: "φ", chi: "χ", psi: "ψ", omega: "ω",
    Gamma: "Γ", Delta: "Δ", Theta: "Θ", Lambda: "Λ", Phi: "Φ", Psi: "Ψ", Omega: "Ω",
    Sigma: "Σ", ge: "≥", geq: "≥", le: "≤", leq: "≤", in: "∈", infty: "∞", to: "→",
    cdot: "·", times: "×", nabla: "∇", partial: "∂", succeq: "⪰", preceq: "⪯",
    approx: "≈", neq: "≠", ne: "≠", sum: "Σ", min: "min", max: "max", quad: " ",
    qquad: " ", top: "ᵀ", mid: "|", lVert: "‖", rVert: "‖", Vert: "‖", "|": "‖",
    dot: "", hat: "", bar: "", tilde: "", mathrm: "", mathcal: "", mathbf: "",
    mathbb: "", operatorname: "", text: "", left: "", right: "", big: "", Big: "",
    bigl: "", bigr: "", tfrac: "", frac: "", sqrt: "√", ",": " ", ";": " ", "!": "",
  };

  // Spell simple TeX in Unicode; null when something is left that cannot be read.
  function texToText(tex) {
    let s = tex.trim().replace(/^\\[([]|\\[)\]]$/g, "").replace(/^\$+|\$+$/g, "");
    s = s.replace(/\\frac\{([^{}]*)\}\{([^{}]*)\}/g, "($1)/($2)");
    s = s.replace(/\\([A-Za-z]+|[|,;!])/g, (m, name) => (name in GREEK ? GREEK[name] : m));
    s = s.replace(/[_^]\{([^{}]*)\}/g, "$1").replace(/[_^]/g, "");
    s = s.replace(/[{}]/g, "").replace(/&/g, " ").replace(/\s+/g, " ").trim();
    return s.includes("\\") || s.length > 60 ? null : s;
  }

  function htmlToText(htmlString, anchor) {
    const doc = new DOMParser().parseFromString(htmlString, "text/html");
    for (const query of CHROME) doc.querySelectorAll(query).forEach((el) => el.remove());
    doc.querySelectorAll("div.math, span.math").forEach((el) => {
      const text = texToText(el.textContent);
      const block = el.tagName === "DIV";
      el.replaceWith(doc.createTextNode(text === null ? (block ? " … " : "…") : ` ${text} `));
    });
    const main = doc.querySelector("article") || doc.querySelector('[role="main"]');
    if (!main) return "";
    const block = anchor ? main.querySelector(anchor) : null;
    return (block || main).textContent.replace(/\s+/g, " ");
  }

  // Fetch a result's page only once its list item is within a screen of the viewport.
  function lazyPages() {
    const realFetch = window.fetch.bind(window);
    const pages = new Map();  // URL -> Promise of its text
    const root = document.documentElement.dataset.content_root || "";
    const load = (url) => {
      if (!pages.has(url)) pages.set(url, realFetch(url).then((r) => (r.ok ? r.text() : "")));
      return pages.get(url);
    };
    const observer = "IntersectionObserver" in window
      ? new IntersectionObserver((entries) => {
          for (const entry of entries) {
            if (!entry.isIntersecting) continue;
            observer.unobserve(entry.target);
            entry.target._cbfdocsLoad();
          }
        }, {rootMargin: "100% 0px"})
      : null;
    window.fetch = (input, init) => {
      const url = typeof input === "string" ? input : input.url;
      const ours = typeof input === "string" && url.startsWith(root) && /\.html$/.test(url);
      if (!ours || init !== undefined || !observer || typeof Search === "undefined") {
        return realFetch(input, init);
      }
      return new Promise((resolve) => {
        // Sphinx appends the result's list item right after asking for its page.
        setTimeout(() => {
          const item = Search.output && Search.output.lastElementChild;
          const answer = () => resolve({ok: true, text: () => load(url)});
          if (!item) { answer(); return; }
          item._cbfdocsLoad = answer;
          observer.observe(item);
        }, 0);
      });
    };
  }

  window.cbfdocsSearch = {texToText};
  if (/\/search\.html$/.test(window.location.pathname)) lazyPages();
  document.addEventListener("DOMContentLoaded", () => {
    if (typeof Search === "undefined" || !Search.htmlToText) return;
    Search.htmlToText = htmlToText;
  });
})();
