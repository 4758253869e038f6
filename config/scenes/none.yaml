# No scene obstacles: the controller still avoids self-collisions (robots/mbot.yaml's
# collision settings) and whatever arrives on ~obstacles (visualization_msgs/MarkerArray).
static_obstacles: []
