MOVE barm TO A WITH SPEED = 3;
MOVE barm TO B WITH FORCE Z = 1*ounces;
