-- Chase the ball and steer around two cones (examples/script/chase.xml).
-- `controlled` = {"striker"}, `referenced` = {"ball", "cone1", "cone2"}: ids, in declared order.
-- positions[id] = {x, y, theta}, speeds[id] = {vx, vy, omega}: global frame, metres, radians.

local SPEED = 1.2 -- m/s towards the ball
local SLOW = 0.5  -- m: slow down this close to the ball...
local STOP = 0.15 -- m: ...and stop this far from its centre
local RANGE = 0.5 -- m: a cone pushes within this distance
local PUSH = 4.0  -- m/s of push per metre inside the range

function speeds(positions, speeds)
  local ball = positions[referenced[1]]
  local out = {}
  for _, id in ipairs(controlled) do
    local p = positions[id]
    local gap = distance(ball, p) - STOP
    local v = scale(normalize(sub(ball, p)), SPEED * math.max(0, math.min(1, gap / SLOW)))
    for k = 2, #referenced do
      local cone = positions[referenced[k]]
      local d = distance(p, cone)
      if d < RANGE then
        v = add(v, scale(normalize(sub(p, cone)), PUSH * (RANGE - d)))
      end
    end
    out[id] = {v[1], v[2], 0}
  end
  return out
end
