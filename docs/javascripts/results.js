// The results page's table: sort by a clicked column title (again: reversed), filter by the selects.
// Numbers sort by their data-value (the interval shown beside them is not part of the order).
document.addEventListener("DOMContentLoaded", () => {
  const table = document.querySelector("table.evc-results");
  if (!table) return;
  const body = table.tBodies[0];
  const rows = Array.from(body.rows);
  const key = (row, i, numeric) => {
    const cell = row.cells[i];
    if (!numeric) return cell.textContent.trim();
    const v = parseFloat(cell.dataset.value);
    return Number.isNaN(v) ? Infinity : v;  // missing values last
  };
  table.querySelectorAll("th[data-sort]").forEach((th, i) => {
    th.style.cursor = "pointer";
    th.title = "sort";
    th.addEventListener("click", () => {
      const numeric = th.dataset.sort === "number";
      const ascending = th.getAttribute("aria-sort") !== "ascending";
      table.querySelectorAll("th").forEach((other) => other.removeAttribute("aria-sort"));
      th.setAttribute("aria-sort", ascending ? "ascending" : "descending");
      const sorted = rows.slice().sort((a, b) => {
        const x = key(a, i, numeric), y = key(b, i, numeric);
        const order = numeric ? x - y : String(x).localeCompare(String(y));
        return ascending ? order : -order;
      });
      sorted.forEach((row) => body.appendChild(row));
    });
  });
  const filters = Array.from(document.querySelectorAll("select.evc-filter"));
  const apply = () => {
    rows.forEach((row) => {
      row.hidden = !filters.every((f) => !f.value || row.dataset[f.dataset.key] === f.value);
    });
  };
  filters.forEach((f) => f.addEventListener("change", apply));
});
