// markdown.js: the small, safe subset of Markdown the study's texts use (crates/study/src/texts.rs):
// paragraphs, `#` headings, `-`/`*` and `1.` lists, **bold**, *italic*, `code`, [links](https://..)
// and <kbd>key</kbd>. Everything else is shown as text: the study file is the researcher's, but
// the page never turns a text into markup beyond this list (no raw HTML, no javascript: links).

const escape = (s) => s.replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;').replace(/"/g, '&quot;');

/** The inline markup of one escaped line. */
function inline(text) {
  return escape(text)
    .replace(/&lt;kbd&gt;(.*?)&lt;\/kbd&gt;/g, '<kbd>$1</kbd>')
    .replace(/`([^`]+)`/g, '<code>$1</code>')
    .replace(/\*\*([^*]+)\*\*/g, '<strong>$1</strong>')
    .replace(/\*([^*]+)\*/g, '<em>$1</em>')
    .replace(/\[([^\]]+)\]\(((?:https?:\/\/|mailto:)[^)\s]+)\)/g, '<a href="$2" target="_blank" rel="noopener">$1</a>');
}

/** Markdown `md` as HTML (the subset above). */
export function markdown(md) {
  const out = [];
  let para = [];
  let list = null; // {tag, items: [lines]}
  const flushPara = () => {
    if (para.length) out.push(`<p>${inline(para.join(' '))}</p>`);
    para = [];
  };
  const flushList = () => {
    if (list) out.push(`<${list.tag}>${list.items.map((i) => `<li>${inline(i.join(' '))}</li>`).join('')}</${list.tag}>`);
    list = null;
  };
  for (const raw of String(md || '').split('\n')) {
    const line = raw.trimEnd();
    const item = line.match(/^\s*(?:([-*])|(\d+)\.)\s+(.*)$/);
    const heading = line.match(/^(#{1,3})\s+(.*)$/);
    if (!line.trim()) {
      flushPara();
      flushList();
    } else if (heading) {
      flushPara();
      flushList();
      const level = heading[1].length + 2; // the page's own h1/h2 come first
      out.push(`<h${level}>${inline(heading[2])}</h${level}>`);
    } else if (item) {
      flushPara();
      const tag = item[1] ? 'ul' : 'ol';
      if (!list || list.tag !== tag) {
        flushList();
        list = { tag, items: [] };
      }
      list.items.push([item[3]]);
    } else if (list && /^\s+/.test(raw)) {
      list.items[list.items.length - 1].push(line.trim()); // a list item's continuation line
    } else {
      flushList();
      para.push(line.trim());
    }
  }
  flushPara();
  flushList();
  return out.join('\n');
}
