// labels.js: who each chef is, in one place for every page (play, replay, the admin's live view,
// the spoken kitchen description), and the recipe size the pot badge and the sentences count to.
//
// A game has one or more people and robots for the other seats: the play page learns the people
// from `welcome.people`, the admin's live view from its `people`, the replay viewer from the log
// header's `agents` (`human`). Nothing here assumes two players or a robot partner.

/** The recipe size when the page was not told one (the reference's `max_num_ingredients`). */
export const DEFAULT_RECIPE_SIZE = 3;

/** The recipe size from a layout message (`welcome.layout.max_ingredients`), else the default. */
export function recipeSize(layout) {
  const n = Number(layout?.max_ingredients);
  return Number.isInteger(n) && n > 0 ? n : DEFAULT_RECIPE_SIZE;
}

/**
 * Short labels over each chef, by player index. `you` is the index this page speaks for (or null),
 * `people` the indices people play (`you` among them or not); `youText` names `you` ('YOU' on the
 * play page, a participant id on the admin's). With more than two chefs each label carries its
 * number; `partner` names another person ('PARTNER' to a player, 'HUMAN' to an observer).
 */
export function chefLabels(count, you, people, { youText = 'YOU', partner = 'PARTNER' } = {}) {
  const many = count > 2;
  return Array.from({ length: count }, (_, i) => {
    if (i === you) return youText;
    const n = many ? ` ${i + 1}` : '';
    return people.includes(i) ? `${partner}${n}` : `ROBOT${n}`;
  });
}

/** A chef in a sentence: "You", "Your partner (P2)", "The robot (P3)"; `you` may be null. */
export function chefName(i, you, people) {
  if (i === you) return 'You';
  const p = `P${i + 1}`;
  if (people.includes(i)) return you === null ? `The person playing ${p}` : `Your partner (${p})`;
  return `The robot (${p})`;
}

/** The people of a log header: every index whose agent is `human`. */
export function peopleOfAgents(agents) {
  return (agents || []).flatMap((a, i) => (a === 'human' ? [i] : []));
}

/** The recipe size written in a layout file's text (`"max_num_ingredients": N`), else the default. */
export function recipeSizeOfSource(source) {
  const m = /["']max_num_ingredients["']\s*:\s*(\d+)/.exec(source || '');
  return m ? Number(m[1]) : DEFAULT_RECIPE_SIZE;
}
