// waiting.js: the waiting room of a game played with a partner (crates/server/src/study_web/room.rs).
//
// Before such a game the page joins the room (POST /study/api/wait) and polls where the participant
// stands (GET /study/api/wait, once a second: the server's per-address limits apply) until a partner
// is found or the condition's fallback is given; meanwhile it shows the time waited and a button to
// stop waiting. Pressing the page's play button again rejoins (a new wait, at the back of the queue).
// A game that already runs (the participant comes back to it from another page or tab) is continued
// without the room: joining again would make them wait as a new arrival beside their running game.

const POLL_MS = 1000;

/** The room's line and button inside `section`, made on first use. */
function elements(section) {
  let status = document.getElementById('waiting-status');
  if (!status) {
    status = document.createElement('p');
    status.id = 'waiting-status';
    status.className = 'notice';
    status.setAttribute('aria-live', 'polite');
    const leave = document.createElement('button');
    leave.id = 'waiting-leave';
    leave.type = 'button';
    leave.textContent = 'Stop waiting';
    section.append(status, leave);
  }
  return { status, leave: document.getElementById('waiting-leave') };
}

/**
 * Waits for a partner when the current game needs one. Resolves `true` when the game may be played
 * now (a partner was found, or a robot partner stands in), `false` when the participant stopped
 * waiting or should try again later (the message says which). `api(method, path, body)` is the
 * page's fetch helper; `section` the game section the room's line goes into.
 */
export async function waitForPartner(api, section) {
  const first = await api('GET', '/study/api/wait');
  if (first.group_size < 2) return true;
  if (first.state === 'none' && (await api('GET', '/study/api/state')).game?.running) return true;
  const { status, leave } = elements(section);
  status.hidden = false;
  leave.hidden = false;
  let stopped = false;
  leave.onclick = async () => {
    stopped = true;
    await api('POST', '/study/api/wait', { leave: true }).catch(() => {});
  };
  let view = await api('POST', '/study/api/wait', {});
  while (view.state === 'waiting' && !stopped) {
    const s = Math.floor(view.waited_ms / 1000);
    status.textContent = `Waiting for a partner… ${s} s so far (at most ${view.wait_s} s).`;
    await new Promise((r) => setTimeout(r, POLL_MS));
    if (!stopped) view = await api('GET', '/study/api/wait');
    // The room forgot them (the server restarted, which empties it): they join again, as a new
    // arrival, rather than being sent to a game nobody was found for.
    if (!stopped && view.state === 'none' && view.group_size >= 2) {
      view = await api('POST', '/study/api/wait', {});
    }
  }
  leave.hidden = true;
  if (stopped || view.state === 'left') {
    status.textContent = 'You stopped waiting. Press the button to wait for a partner again.';
    return false;
  }
  if (view.state === 'playing') {
    status.textContent = 'Your game is running: continuing it.';
    return true;
  }
  if (view.state === 'grouped' || view.state === 'none') {
    status.textContent = 'A partner is here: starting the game.';
    return true;
  }
  if (view.fallback?.startsWith('end:')) {
    // `end:<code>`: the server ended the journey with the fallback's code; the caller shows it.
    status.textContent = 'No partner came in time: the study ends here. Thank you for waiting.';
    return false;
  }
  if (view.fallback === 'retry') {
    status.textContent = 'No partner came in time. Press the button to wait again.';
    return false;
  }
  // `robot:<name>` plays now with a robot partner.
  status.textContent = 'No partner came in time: you play with a robot partner.';
  return true;
}
