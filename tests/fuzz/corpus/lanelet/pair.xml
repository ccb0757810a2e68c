<?xml version="1.0"?>
<commonRoad>
 <lanelet id="1">
  <leftBound><point><x>0</x><y>2</y></point><point><x>25</x><y>2</y></point><point><x>50</x><y>3</y></point></leftBound>
  <rightBound><point><x>0</x><y>-2</y></point><point><x>25</x><y>-2</y></point><point><x>50</x><y>-1</y></point></rightBound>
  <successor ref="2"/>
 </lanelet>
 <lanelet id="2">
  <leftBound><point><x>50</x><y>3</y></point><point><x>75</x><y>6</y></point></leftBound>
  <rightBound><point><x>50</x><y>-1</y></point><point><x>75</x><y>2</y></point></rightBound>
 </lanelet>
</commonRoad>
