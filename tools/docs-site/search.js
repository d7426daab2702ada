// The catalogue's search box: filters window.IMPACT_FMU_BLOCKS (written by
// docs_site.py into search-index.js) as the user types. A block matches when
// every word of the query is in its identifier, IMPACT name, library,
// description or port names (case-insensitive).
"use strict";

(function () {
  const blocks = window.IMPACT_FMU_BLOCKS || [];
  const box = document.getElementById("search");
  const results = document.getElementById("search-results");
  const count = document.getElementById("search-count");

  function searchText(block) {
    const ports = block.inputs.concat(block.outputs).map(function (p) { return p.name; });
    return [block.identifier, block.impactName, block.library, block.description].concat(ports).join(" ").toLowerCase();
  }
  const haystacks = blocks.map(searchText);

  function show(query) {
    const words = query.toLowerCase().split(/\s+/).filter(function (w) { return w.length > 0; });
    results.replaceChildren();
    if (words.length === 0) {
      count.textContent = "";
      return;
    }
    const found = blocks.filter(function (block, i) {
      return words.every(function (w) { return haystacks[i].includes(w); });
    });
    found.forEach(function (block) {
      const item = document.createElement("li");
      const link = document.createElement("a");
      link.href = block.page || ("#block-" + block.identifier);
      link.textContent = block.identifier;
      item.appendChild(link);
      item.appendChild(document.createTextNode(
        " (" + block.library + (block.impactName ? ", " + block.impactName : "") + "): " + block.description));
      results.appendChild(item);
    });
    count.textContent = found.length + (found.length === 1 ? " block" : " blocks") + " found";
  }

  box.addEventListener("input", function () { show(box.value); });
  show(box.value);
})();
