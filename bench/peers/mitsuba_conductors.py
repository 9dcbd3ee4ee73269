import mitsuba as mi, os, glob
mi.set_variant('scalar_rgb')
d=os.path.join(os.path.dirname(mi.__file__),'data','ior')
names=sorted({os.path.basename(f).split('.')[0] for f in glob.glob(d+'/*.eta.spd')})
for n in names:
    try:
        b=mi.load_dict({'type':'conductor','material':n})
        p=mi.traverse(b)
        eta=p['eta.value']; k=p['k.value']
        print(n, *[float(x) for x in eta], *[float(x) for x in k])
    except Exception as e:
        print("#", n, e)
