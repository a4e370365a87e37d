MOVE barm bolt_grasp;
OPEN bhand 2*inches;
