this is not a robot <robot
